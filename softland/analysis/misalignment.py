"""The yaw torque a misaligned lander's thrusters cannot cancel (issue 20, docs/controllability.md).

The six thrusters are canted radially, so the nominal lander has no yaw torque and no yaw
authority (Eq. 3: every p_i x d_i is horizontal). Tilt a thruster by a fraction of a degree
and it gives a yaw torque c_i T_i about the body z axis. Since every T_i >= T_min > 0, the
thrusts can cancel it only by moving thrust between thrusters of opposite c_i while keeping the
roll and pitch torques at zero and the axial force the descent needs, a linear programme per
lander. Where its least |yaw torque| is tau > 0, the yaw rate grows by at least tau / I_z each
second whatever the controller does (time-sharing between axial forces only reaches the convex
hull of the programme's points, so the least average torque at an average axial force is the
programme's answer at that force).
"""

from __future__ import annotations

import numpy as np


def yaw_torque_range(force_matrix: np.ndarray, torque_matrix: np.ndarray, low: np.ndarray, high: np.ndarray,
                     axial: float) -> np.ndarray:
    """(least, most) yaw torque (N m), (N, 2), of each lander (N leading) whose thrusts T in
    [low, high] ((N, 6), N) give zero roll and pitch torque and the axial force ``axial`` (N);
    NaN where no thrust pattern balances the roll and pitch torques at that force.
    ``force_matrix``, ``torque_matrix``: (N, 3, 6) of Eqs. (2)-(3) (e.g. a
    :class:`softland.env.dispersions.Dispersed` lander's). Two linear programmes per lander
    (cvxpy + Clarabel, the optimal extra)."""
    try:
        import cvxpy as cp
    except ImportError:
        raise ImportError("the yaw torque range is a linear programme: pip install 'softland-rl[optimal]' (cvxpy, clarabel)") from None

    t = cp.Variable(6)
    g_xy, f_z, g_z = cp.Parameter((2, 6)), cp.Parameter(6), cp.Parameter(6)
    lo, hi = cp.Parameter(6), cp.Parameter(6)
    cons = [g_xy @ t == 0, f_z @ t == axial, t >= lo, t <= hi]
    problems = [cp.Problem(cp.Minimize(g_z @ t), cons), cp.Problem(cp.Maximize(g_z @ t), cons)]
    out = np.full((len(force_matrix), 2), np.nan)
    for i in range(len(force_matrix)):
        g_xy.value, g_z.value, f_z.value = torque_matrix[i, :2], torque_matrix[i, 2], force_matrix[i, 2]
        lo.value, hi.value = low[i], high[i]
        for k, problem in enumerate(problems):
            problem.solve(solver=cp.CLARABEL)
            if problem.status not in ("optimal", "optimal_inaccurate"):
                out[i] = np.nan
                break
            out[i, k] = float(problem.value)
    return out


def least_yaw_torque(torque_range: np.ndarray) -> np.ndarray:
    """|yaw torque| (N,) the thrusts cannot go below: 0 where the range of
    :func:`yaw_torque_range` holds 0 (NaN stays NaN)."""
    lo, hi = torque_range[:, 0], torque_range[:, 1]
    return np.where((lo <= 0.0) & (hi >= 0.0), 0.0, np.minimum(np.abs(lo), np.abs(hi)))


def least_final_yaw_rate(torque_range: np.ndarray, yaw_rate: np.ndarray, flight_time: float, inertia_z: np.ndarray) -> np.ndarray:
    """|yaw rate| (rad/s) the lander cannot end a flight of ``flight_time`` s below, from its yaw
    rate now: r + tau T / I_z with the average torque tau anywhere in the range (the time average
    of torques stays in the range, which is convex). Ignores the gyroscopic coupling of Eq. (9)."""
    want = -yaw_rate * inertia_z / flight_time  # the average torque that would stop it exactly
    tau = np.clip(want, torque_range[:, 0], torque_range[:, 1])
    return np.abs(yaw_rate + tau * flight_time / inertia_z)
