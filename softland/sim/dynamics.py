"""6-DOF lander dynamics as pure functions of (state, thrust, params) over a batch axis.

State (N, 14): r (surface frame, z up, origin at the target) | v (surface frame) |
Q (scalar first, body -> surface) | omega_b = (p, q, r) | m.

Translation is integrated in the surface frame, v' = C_b^e T_b / m + g + F_wind / m,
r' = v: the same motion as Eq. (4)'s body-frame form (a test integrates Eq. (4)
literally and compares). Rotation: omega' = I^-1 (M_b - omega x I omega), Eq. (6)
with the torque the paper drops; Q' = 1/2 Q (0, omega). Mass: Eq. (8) with g0,
m' = -sum(T_i) / (I_sp g0). Inertia: Eq. (9), a uniform box recomputed from the
current mass; because I is proportional to m, I^-1 (omega x I omega) is mass-free.

The code works column by column, so states are best kept in Fortran order
(``np.zeros((N, 14), order="F")``): each state component is then contiguous.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from softland.scenario import ScenarioConfig
from softland.sim.thrusters import force_matrix, torque_matrix

POS, VEL, QUAT, RATE, MASS = slice(0, 3), slice(3, 6), slice(6, 10), slice(10, 13), 13
STATE_DIM = 14


class LanderParams(NamedTuple):
    """Constants of the dynamics, precomputed from a scenario: one lander's for the whole batch,
    or with a leading batch axis on every field but gravity, each lander's own (dispersions)."""

    force_matrix: np.ndarray  # (3, 6) or (N, 3, 6), Eq. (2)
    torque_matrix: np.ndarray  # (3, 6) or (N, 3, 6), Eq. (3)
    inertia_per_mass: np.ndarray  # (3,) or (N, 3), diag(I) / m of Eq. (9)
    gravity: float  # m/s^2 along -z
    exhaust_velocity: float | np.ndarray  # I_sp g0, m/s; or (N,)
    dry_mass: float | np.ndarray  # kg; or (N,)


def make_params(scenario: ScenarioConfig) -> LanderParams:
    lander = scenario.lander
    a, b, c = lander.size
    k = np.array([b * b + c * c, a * a + c * c, a * a + b * b]) / 12.0
    return LanderParams(
        force_matrix=force_matrix(lander),
        torque_matrix=torque_matrix(lander),
        inertia_per_mass=k,
        gravity=scenario.world.gravity,
        exhaust_velocity=lander.isp * lander.g0,
        dry_mass=lander.dry_mass,
    )


def inertia(mass: np.ndarray, params: LanderParams) -> np.ndarray:
    """Diagonal of I (N, 3), Eq. (9)."""
    return mass[:, None] * params.inertia_per_mass


def state_derivative(
    s: np.ndarray,
    force_b: np.ndarray,
    torque_b: np.ndarray,
    mass_rate: np.ndarray,
    ext_force: np.ndarray,
    params: LanderParams,
) -> np.ndarray:
    """ds/dt (N, 14) for body force and torque (N, 3), mass rate (N,) and external surface-frame force (N, 3)."""
    q0, q1, q2, q3 = s[:, 6], s[:, 7], s[:, 8], s[:, 9]
    p, q, r = s[:, 10], s[:, 11], s[:, 12]
    m = s[:, 13]
    fx, fy, fz = force_b[:, 0], force_b[:, 1], force_b[:, 2]
    # C_b^e f as f + q0 t + u x t with t = 2 u x f, u = (q1, q2, q3)
    tx = 2.0 * (q2 * fz - q3 * fy)
    ty = 2.0 * (q3 * fx - q1 * fz)
    tz = 2.0 * (q1 * fy - q2 * fx)
    out = np.empty_like(s)
    out[:, 0:3] = s[:, 3:6]
    inv_m = 1.0 / m
    out[:, 3] = (fx + q0 * tx + q2 * tz - q3 * ty + ext_force[:, 0]) * inv_m
    out[:, 4] = (fy + q0 * ty + q3 * tx - q1 * tz + ext_force[:, 1]) * inv_m
    out[:, 5] = (fz + q0 * tz + q1 * ty - q2 * tx + ext_force[:, 2]) * inv_m - params.gravity
    out[:, 6] = -0.5 * (q1 * p + q2 * q + q3 * r)
    out[:, 7] = 0.5 * (q0 * p + q2 * r - q3 * q)
    out[:, 8] = 0.5 * (q0 * q + q3 * p - q1 * r)
    out[:, 9] = 0.5 * (q0 * r + q1 * q - q2 * p)
    kx, ky, kz = np.moveaxis(params.inertia_per_mass, -1, 0)
    out[:, 10] = torque_b[:, 0] * inv_m / kx - q * r * ((kz - ky) / kx)
    out[:, 11] = torque_b[:, 1] * inv_m / ky - p * r * ((kx - kz) / ky)
    out[:, 12] = torque_b[:, 2] * inv_m / kz - p * q * ((ky - kx) / kz)
    out[:, 13] = -mass_rate
    return out


def rk4_step(
    s: np.ndarray,
    thrust: np.ndarray,
    ext_force: np.ndarray,
    params: LanderParams,
    dt: float,
    substeps: int = 1,
    yaw_couple: tuple[np.ndarray, np.ndarray] | None = None,
) -> np.ndarray:
    """Advance states (N, 14) by ``dt`` with classical RK4, thrusts (N, 6) held constant.

    Thrusts must already respect the fuel left (see :func:`fuel_limited_thrust`).
    ``yaw_couple``: an RCS's (yaw torque (N,), propellant flow (N,)), held as the thrusts are.
    The quaternion is renormalised after each substep.
    """
    force_b, torque_b = body_force(thrust, params.force_matrix), body_force(thrust, params.torque_matrix)
    mass_rate = flow(thrust, params.exhaust_velocity)
    if yaw_couple is not None:
        torque_b[:, 2] += yaw_couple[0]
        mass_rate = mass_rate + yaw_couple[1]
    h = dt / substeps

    def f(x):
        return state_derivative(x, force_b, torque_b, mass_rate, ext_force, params)

    for _ in range(substeps):
        k1 = f(s)
        k2 = f(s + (0.5 * h) * k1)
        k3 = f(s + (0.5 * h) * k2)
        k4 = f(s + h * k3)
        s = s + (h / 6.0) * (k1 + 2.0 * (k2 + k3) + k4)
        q = s[:, QUAT]
        q /= np.sqrt((q * q).sum(axis=1, keepdims=True))
    return s


def body_force(thrust: np.ndarray, matrix: np.ndarray) -> np.ndarray:
    """F T or G T (N, 3) for thrusts (N, 6) and a matrix (3, 6) shared by the batch or (N, 3, 6) per lander.

    Summed thruster by thruster, in the compiled step's order, not by a BLAS product, whose
    rounding for a lander would depend on the batch size and the CPU (docs/reproducibility.md)."""
    columns = matrix.T if matrix.ndim == 2 else np.moveaxis(matrix, -1, 0)  # (6, 3) or (6, N, 3)
    out = thrust[:, 0:1] * columns[0]
    for j in range(1, thrust.shape[1]):
        out = out + thrust[:, j : j + 1] * columns[j]
    return out


def flow(thrust: np.ndarray, exhaust_velocity, dt: float = 1.0) -> np.ndarray:
    """Propellant burnt per ``dt`` (N,), Eq. (8): sum(T_i) dt / (I_sp g0), one I_sp g0 or (N,)."""
    if np.ndim(exhaust_velocity) == 0:
        k = dt / exhaust_velocity
        out = thrust[:, 0] * k
        for j in range(1, thrust.shape[1]):
            out = out + thrust[:, j] * k
        return out
    return thrust.sum(axis=1) * (dt / exhaust_velocity)


def fuel_limited_thrust(thrust: np.ndarray, mass: np.ndarray, params: LanderParams, dt: float, other_flow: np.ndarray | None = None):
    """Scale thrusts so a control period burns at most the fuel left.

    Returns (thrust, exhausted) where ``exhausted`` (N,) marks landers whose fuel
    ran out during this period. Constant thrust gives linear mass loss, so the
    scaled thrust empties the tank exactly at the period's end. ``other_flow`` (N,), kg/s:
    propellant drawn from the same tank besides (an RCS's); then the scale (N,) that it too must take
    comes third.
    """
    fuel_left = np.maximum(mass - params.dry_mass, 0.0)
    burn = flow(thrust, params.exhaust_velocity, dt)
    if other_flow is not None:
        burn = burn + other_flow * dt
    scale = np.where(burn > fuel_left, fuel_left / np.maximum(burn, 1e-300), 1.0)
    exhausted = scale < 1.0
    if other_flow is not None:
        return thrust * scale[:, None], exhausted, scale
    return thrust * scale[:, None], exhausted
