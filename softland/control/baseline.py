"""Classical baseline: velocity tracking of v_ref with gravity compensation, a
thrust-vector attitude loop and bounded allocation of the six thrusts.

It reads the full state (position, velocity, attitude, rates, mass), as a GNC
stack would from its navigation filter, so it is a reference row for Table 5
rather than a competitor on the RL agents' observation (Eq. 38).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from softland.env.reference import reference_velocity
from softland.env.vector import VectorLanderEnv
from softland.sim.dynamics import inertia
from softland.sim.rotation import dcm_earth_to_body
from softland.sim.thrusters import action_from_thrust


@dataclass(frozen=True)
class BaselineGains:
    velocity_horizontal: float = 0.5  # 1/s
    velocity_vertical: float = 1.0  # 1/s
    max_tilt_deg: float = 6.0  # commanded thrust-axis tilt limit
    attitude_bandwidth: float = 1.5  # rad/s, natural frequency of the attitude loop
    attitude_damping: float = 1.0


class BaselineController:
    """Policy ``controller(obs) -> action (N, 6)`` for a :class:`VectorLanderEnv` (reads ``env.state``)."""

    def __init__(self, env: VectorLanderEnv, gains: BaselineGains | None = None):
        self.env = env
        self.gains = gains or BaselineGains()
        lander = env.scenario.lander
        self.t_min, self.t_max = lander.t_min, lander.t_max
        self.cos_cant = np.cos(np.deg2rad(lander.cant_deg))
        self.alloc = np.linalg.pinv(env.params.torque_matrix[:2])  # (6, 2): least-norm thrusts for (Mx, My)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        env, g = self.env, self.gains
        ref = env.scenario.reference
        s = env.state
        r, v, q, w, m = s[:, 0:3], s[:, 3:6], s[:, 6:10], s[:, 10:13], s[:, 13]
        # translational loop: a = K (v_ref - v) + dv_ref/dt + g
        v_ref = reference_velocity(r, ref)
        if ref.mode == "guidance":
            k = np.where(r[:, 2] >= ref.h1, ref.k_v1, ref.k_v2)[:, None]
            a_ff = -v / k
        else:
            a_ff = np.zeros_like(v)
        gain = np.array([g.velocity_horizontal, g.velocity_horizontal, g.velocity_vertical])
        acc = gain * (v_ref - v) + a_ff
        acc[:, 2] += env.params.gravity
        force = m[:, None] * acc
        # limit the thrust axis tilt
        horiz = np.hypot(force[:, 0], force[:, 1])
        vert = np.maximum(force[:, 2], 1e-6)
        max_h = vert * np.tan(np.deg2rad(g.max_tilt_deg))
        scale = np.where(horiz > max_h, max_h / np.maximum(horiz, 1e-12), 1.0)
        force[:, :2] *= scale[:, None]
        force[:, 2] = vert
        direction = force / np.linalg.norm(force, axis=1, keepdims=True)
        # attitude loop: rotate body z towards the commanded direction
        c_eb = dcm_earth_to_body(q)
        z_body = c_eb[:, 2, :]  # body z axis in the surface frame
        err_b = np.einsum("nij,nj->ni", c_eb, np.cross(z_body, direction))
        wn, zeta = g.attitude_bandwidth, g.attitude_damping
        torque = inertia(m, env.params) * (wn * wn * err_b - 2.0 * zeta * wn * w)
        # bounded allocation: torque first, then the mean thrust within what is left
        axial = np.maximum(np.einsum("ni,ni->n", force, z_body), 0.0)
        delta = torque[:, :2] @ self.alloc.T
        spread = delta.max(axis=1) - delta.min(axis=1)
        shrink = np.minimum(1.0, (self.t_max - self.t_min) / np.maximum(spread, 1e-12))
        delta *= shrink[:, None]
        mean = np.clip(axial / (6.0 * self.cos_cant), self.t_min - delta.min(axis=1), self.t_max - delta.max(axis=1))
        thrust = mean[:, None] + delta
        return action_from_thrust(np.clip(thrust, self.t_min, self.t_max), env.scenario.lander)
