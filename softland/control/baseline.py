"""Classical baseline: velocity tracking of v_ref with gravity compensation, a
thrust-vector attitude loop and bounded allocation of the six thrusts.

It reads the true state (position, velocity, attitude, rates, mass) from the env's
:class:`~softland.env.truth.Truth`, as a GNC stack would from its navigation filter, so it is a
reference row for Table 5 rather than a competitor on the RL agents' observation (Eq. 38). It knows
nothing of failed thrusters; :func:`softland.control.recovery.recovering` hands its landers, or any
policy's, to the recovery guidance where a row is told of them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from softland.control.attitude import ThrustVectorControl
from softland.control.privileged import Privileged
from softland.env.reference import reference_velocity
from softland.env.truth import Truth
from softland.env.vector import VectorLanderEnv
from softland.sim.dynamics import MASS, POS, VEL


@dataclass(frozen=True)
class BaselineGains:
    velocity_horizontal: float = 0.5  # 1/s
    velocity_vertical: float = 1.0  # 1/s
    max_tilt_deg: float = 6.0  # commanded thrust-axis tilt limit
    attitude_bandwidth: float = 1.5  # rad/s, natural frequency of the attitude loop
    attitude_damping: float = 1.0


class BaselineController(Privileged):
    """``controller(obs, truth) -> action (N, 6)`` for the landers of a :class:`VectorLanderEnv`."""

    VERSION = 1  # of its flight for the same gains; records keep it: bump when the same gains fly otherwise

    def __init__(self, env: VectorLanderEnv, gains: BaselineGains | None = None):
        self.reference, self.gravity = env.scenario.reference, env.params.gravity
        self.gains = gains or BaselineGains()
        self.attitude = ThrustVectorControl(env, self.gains.attitude_bandwidth, self.gains.attitude_damping)

    def __call__(self, obs: np.ndarray, truth: Truth) -> np.ndarray:
        g, ref, s = self.gains, self.reference, truth.state
        r, v, m = s[:, POS], s[:, VEL], s[:, MASS]
        # translational loop: a = K (v_ref - v) + dv_ref/dt + g
        v_ref = reference_velocity(r, ref)
        if ref.mode == "guidance":
            k = np.where(r[:, 2] >= ref.h1, ref.k_v1, ref.k_v2)[:, None]
            a_ff = -v / k
        else:
            a_ff = np.zeros_like(v)
        gain = np.array([g.velocity_horizontal, g.velocity_horizontal, g.velocity_vertical])
        acc = gain * (v_ref - v) + a_ff
        acc[:, 2] += self.gravity
        force = m[:, None] * acc
        # limit the thrust axis tilt
        horiz = np.hypot(force[:, 0], force[:, 1])
        vert = np.maximum(force[:, 2], 1e-6)
        max_h = vert * np.tan(np.deg2rad(g.max_tilt_deg))
        scale = np.where(horiz > max_h, max_h / np.maximum(horiz, 1e-12), 1.0)
        force[:, :2] *= scale[:, None]
        force[:, 2] = vert
        return self.attitude(force, truth)
