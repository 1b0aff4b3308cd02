"""What a lander with one thruster off can still do (issue 20, item 4), from the force and torque
matrices of Eqs. (2)-(3).

With thruster j at 0 N and the other five in [T_min, T_max], holding the attitude needs zero
roll and pitch torque, G_xy T = 0; the axial force cos(phi) sum(T) is then confined to
:func:`balanced_thrust_range`. For the paper's lander that band is [6,736, 9,302] N instead of
[5,774, 15,397] N: the least balanced thrust exceeds the full lander's weight (6,309 N on
Mars), so once a thruster is off the lander can only brake, and :func:`vertical_landing_possible`
says from which heights and speeds it can still touch down softly (docs/controllability.md).
The allocation that flies such a lander is :class:`softland.control.allocation.FailedThrusterAllocation`.
"""

from __future__ import annotations

import math

import numpy as np

from softland.scenario import LanderConfig
from softland.sim.thrusters import force_matrix, torque_matrix


def balanced_thrust_range(lander: LanderConfig, failed: int | None) -> tuple[float, float]:
    """(least, most) axial force in N with zero roll and pitch torque, thruster ``failed`` at 0 N
    (None: all six work). A linear programme over the thrusts (cvxpy + Clarabel, the optimal extra)."""
    try:
        import cvxpy as cp
    except ImportError:
        raise ImportError("the balanced thrust band of a lander with a thruster off is a linear programme: "
                          "pip install 'softland-rl[optimal]' (cvxpy, clarabel)") from None

    G, F = torque_matrix(lander)[:2], force_matrix(lander)[2]
    t = cp.Variable(6)
    working = [i for i in range(6) if i != failed]
    cons = [G @ t == 0, t[working] >= lander.t_min, t[working] <= lander.t_max]
    if failed is not None:
        cons.append(t[failed] == 0)
    out = []
    for sense in (cp.Minimize, cp.Maximize):
        problem = cp.Problem(sense(F @ t), cons)
        problem.solve(solver=cp.CLARABEL)
        if problem.status not in ("optimal", "optimal_inaccurate"):
            raise ValueError(f"no thrust pattern balances the torque with thruster {failed} off ({problem.status})")
        out.append(float(F @ t.value))
    return out[0], out[1]


def vertical_landing_possible(height, descent_speed, mass, thrust_range: tuple[float, float], gravity: float, max_tilt_deg: float,
                              touchdown_speed: float):
    """Whether a constant vertical deceleration within reach brings a lander at ``height`` (m) falling
    at ``descent_speed`` (m/s, > 0 downwards) to the ground below ``touchdown_speed``: the least
    deceleration tilts the thrust by ``max_tilt_deg``, the most is upright at full balanced thrust.
    Mass is held at its value now (it only falls, which raises both ends of the band), so this
    is the envelope at the moment of failure, not a guarantee."""
    lo, hi = thrust_range
    a_lo = lo * math.cos(math.radians(max_tilt_deg)) / np.asarray(mass) - gravity
    a_hi = hi / np.asarray(mass) - gravity
    h = np.maximum(np.asarray(height, dtype=float), 1e-9)
    v2 = np.asarray(descent_speed, dtype=float) ** 2
    need_lo = (v2 - touchdown_speed**2) / (2 * h)  # less than this and it hits too fast
    need_hi = v2 / (2 * h)  # more than this and it stops above the ground (and, braking only, climbs)
    return (np.maximum(need_lo, a_lo) <= np.minimum(need_hi, a_hi)) & (np.asarray(descent_speed) > 0)
