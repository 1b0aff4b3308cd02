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
                     axial: float | np.ndarray) -> np.ndarray:
    """(least, most) yaw torque (N m), (N, 2), of each lander (N leading) whose thrusts T in
    [low, high] ((N, 6), N) give zero roll and pitch torque and the axial force ``axial`` (N; one
    for all or one a lander); NaN where no thrust pattern balances the roll and pitch torques at that force.
    ``force_matrix``, ``torque_matrix``: (N, 3, 6) of Eqs. (2)-(3) (e.g. a
    :class:`softland.env.dispersions.Dispersed` lander's). Two linear programmes per lander
    (cvxpy + Clarabel, the optimal extra)."""
    try:
        import cvxpy as cp
    except ImportError:
        raise ImportError("the yaw torque range is a linear programme: pip install 'softland-rl[optimal]' (cvxpy, clarabel)") from None

    t = cp.Variable(6)
    g_xy, f_z, g_z = cp.Parameter((2, 6)), cp.Parameter(6), cp.Parameter(6)
    lo, hi, force = cp.Parameter(6), cp.Parameter(6), cp.Parameter()
    cons = [g_xy @ t == 0, f_z @ t == force, t >= lo, t <= hi]
    axial = np.broadcast_to(np.asarray(axial, dtype=float), (len(force_matrix),))
    problems = [cp.Problem(cp.Minimize(g_z @ t), cons), cp.Problem(cp.Maximize(g_z @ t), cons)]
    out = np.full((len(force_matrix), 2), np.nan)
    for i in range(len(force_matrix)):
        g_xy.value, g_z.value, f_z.value = torque_matrix[i, :2], torque_matrix[i, 2], force_matrix[i, 2]
        lo.value, hi.value, force.value = low[i], high[i], axial[i]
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


def uncancellable_yaw_torque(force_matrix: np.ndarray, torque_matrix: np.ndarray, low: np.ndarray, high: np.ndarray,
                             shares: tuple[float, ...] = (0.0, 0.02, 0.5, 0.98, 1.0)) -> np.ndarray:
    """The yaw torque (N m), (N,), that each lander's thrusters cannot cancel with roll and pitch
    balanced: the distance of zero from their :func:`yaw_torque_range`, the most over axial forces
    at ``shares`` of the way from all at ``low`` to all at ``high`` (the range narrows to a point at
    both ends). What an RCS must at least give (docs/paper-notes.md, "The RCS")."""
    f_z = force_matrix[:, 2]
    floor, top = (np.einsum("nk,nk->n", f_z, t) for t in (low, high))
    worst = np.zeros(len(force_matrix))
    for share in shares:
        worst = np.fmax(worst, least_yaw_torque(yaw_torque_range(force_matrix, torque_matrix, low, high, floor + share * (top - floor))))
    return worst


def least_final_yaw_rate(torque_range: np.ndarray, yaw_rate: np.ndarray, flight_time: float, inertia_z: np.ndarray) -> np.ndarray:
    """|yaw rate| (rad/s) the lander cannot end a flight of ``flight_time`` s below, from its yaw
    rate now: r + tau T / I_z with the average torque tau anywhere in the range (the time average
    of torques stays in the range, which is convex). Ignores the gyroscopic coupling of Eq. (9)."""
    want = -yaw_rate * inertia_z / flight_time  # the average torque that would stop it exactly
    tau = np.clip(want, torque_range[:, 0], torque_range[:, 1])
    return np.abs(yaw_rate + tau * flight_time / inertia_z)


def shortest_soft_flight(altitude: np.ndarray, vertical_speed: np.ndarray, least_accel: np.ndarray,
                         most_accel: np.ndarray) -> np.ndarray:
    """The shortest flight (s) that ends at rest on the ground, (N,): coast at the least axial
    acceleration (every thruster at T_min, less gravity: about -0.3 m/s^2 for the paper's lander,
    which nearly hovers), then brake at the most (T_max). Vertical only; ``vertical_speed`` is up
    positive. No flight is shorter: a free fall (the analysis before this one) cannot be flown,
    since the thrusters never go below T_min. NaN where no flight stops on the ground: one too fast
    to stop even braking now, or one that stops above it even coasting (``least_accel`` > 0).

    With constant accelerations v^2 changes by 2 a dh: the coast takes the lander from (h0, v0) to
    (h1, v1) with v1^2 - v0^2 = 2 a_lo (h1 - h0), the brake from there to rest with v1^2 = 2 a_hi h1."""
    h0, v0, a_lo, a_hi = (np.asarray(x, dtype=float) for x in (altitude, vertical_speed, least_accel, most_accel))
    with np.errstate(invalid="ignore", divide="ignore"):
        h1 = (v0 ** 2 - 2.0 * a_lo * h0) / (2.0 * (a_hi - a_lo))  # where the brake starts
        v1 = -np.sqrt(2.0 * a_hi * h1)
        coast = np.where(np.abs(a_lo) > 1e-9, (v1 - v0) / a_lo, (h0 - h1) / np.maximum(-v0, 1e-300))
        flight = coast + -v1 / a_hi
    return np.where((h1 >= 0.0) & (h1 <= h0) & (a_hi > 0.0) & np.isfinite(flight), flight, np.nan)


FLIGHT_MULTIPLES = (1.0, 1.1, 1.25, 1.5, 2.0, 2.5, 3.0, 4.0)  # flights tried, from the shortest soft flight to four times it


def least_touchdown_yaw_rate(force_matrix: np.ndarray, torque_matrix: np.ndarray, low: np.ndarray, high: np.ndarray,
                             mass: np.ndarray, inertia_z: np.ndarray, altitude: np.ndarray, vertical_speed: np.ndarray,
                             yaw_rate: np.ndarray, gravity: float, couple: float = 0.0) -> np.ndarray:
    """The least |yaw rate| (rad/s), (N,), each lander can touch down with, whatever its
    controller: over flights of :data:`FLIGHT_MULTIPLES` times its :func:`shortest_soft_flight`,
    each at the mean axial force its vertical impulse needs, m (g + descent speed / T), the best
    :func:`least_final_yaw_rate`. The full lander's mass and I_z (the mass falls in flight, which
    lowers I_z and speeds the spin-up, so the rate is a lower bound); NaN where no flight stops.
    ``couple``: an RCS's most yaw torque (N m), either way, which widens the thrusters' range by as much."""
    f_z = force_matrix[:, 2]
    accel = [np.einsum("nk,nk->n", f_z, t) / mass - gravity for t in (low, high)]
    shortest = shortest_soft_flight(altitude, vertical_speed, *accel)
    best = np.full(len(mass), np.inf)
    for k in FLIGHT_MULTIPLES:
        flight = k * shortest
        axial = mass * (gravity + np.maximum(-np.asarray(vertical_speed, dtype=float), 0.0) / flight)
        rows = np.flatnonzero(np.isfinite(flight))
        span = yaw_torque_range(force_matrix[rows], torque_matrix[rows], low[rows], high[rows], axial[rows]) + [-couple, couple]
        rate = np.full(len(mass), np.nan)
        rate[rows] = least_final_yaw_rate(span, yaw_rate[rows], flight[rows], inertia_z[rows])
        best = np.fmin(best, rate)
    return np.where(np.isfinite(best), best, np.nan)
