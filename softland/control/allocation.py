"""The thrust allocation of a lander with one thruster off (issue 20, item 4): the five that
work give the roll and pitch torques and the axial force through the force and torque matrices
of Eqs. (2)-(3), the axial force kept inside :func:`softland.analysis.engine_out.balanced_thrust_range`.
:class:`softland.control.attitude.ThrustVectorControl` flies a lander with a failed thruster with it.
"""

from __future__ import annotations

import math

import numpy as np

from softland.analysis.engine_out import balanced_thrust_range
from softland.scenario import LanderConfig
from softland.sim.thrusters import force_matrix, torque_matrix


class FailedThrusterAllocation:
    """Thrusts (N, 6) for roll/pitch torques and an axial force with a known thruster off.

    The axial demand is first kept inside the balanced band. The thrusts start from the balanced
    pattern of that axial force (opposite thruster at T_min, the failed one's neighbours at
    s + T_min, the next two at s: zero torque, as the band's ends of the linear programme) and
    move by the least change, weighted by each thruster's room to its bounds, that gives the
    torque; then they are clipped to [T_min, T_max]."""

    def __init__(self, lander: LanderConfig):
        self.lander = lander
        self.cos_cant = math.cos(math.radians(lander.cant_deg))
        G, F = torque_matrix(lander)[:2], force_matrix(lander)[2]
        self.rows, self.band = {}, {}
        az = np.asarray(lander.azimuths_deg)
        for j in range(6):
            w = [i for i in range(6) if i != j]
            away = np.abs((az[w] - az[j] + 180.0) % 360.0 - 180.0)  # 60, 120 or 180 degrees from the failed one
            self.rows[j] = (w, np.vstack([G[:, w], F[w]]), np.rint(away / 60.0).astype(int))
            self.band[j] = balanced_thrust_range(lander, j)

    def __call__(self, torque_xy: np.ndarray, axial: np.ndarray, failed: np.ndarray) -> np.ndarray:
        t_min, t_max = self.lander.t_min, self.lander.t_max
        thrust = np.zeros((len(failed), 6))
        for j in np.unique(failed):
            rows = np.flatnonzero(failed == j)
            w, a, away = self.rows[int(j)]
            lo, hi = self.band[int(j)]
            force = np.clip(axial[rows], lo, hi)
            s = np.clip((force / self.cos_cant - 3.0 * t_min) / 4.0, t_min, t_max - t_min)[:, None]
            start = np.where(away == 1, s + t_min, np.where(away == 2, s, t_min))  # (n, 5)
            room = np.minimum(start - t_min, t_max - start) + 50.0
            gap = np.column_stack([torque_xy[rows], force]) - np.einsum("nk,ik->ni", start, a)  # (n, 3); einsum, not BLAS: see sim.rotation
            m = np.einsum("ik,nk,jk->nij", a, room, a)
            lam = np.linalg.solve(m, gap[:, :, None])[:, :, 0]
            thrust[np.ix_(rows, w)] = np.clip(start + room * np.einsum("ni,ik->nk", lam, a), t_min, t_max)
        return thrust
