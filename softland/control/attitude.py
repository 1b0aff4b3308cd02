"""Turning a commanded thrust vector into six thruster commands: the attitude loop and the
bounded allocation that every classical controller here shares."""

from __future__ import annotations

import numpy as np

from softland.control.allocation import FailedThrusterAllocation
from softland.env.truth import Truth
from softland.env.vector import VectorLanderEnv
from softland.sim.dynamics import MASS, QUAT, RATE, inertia
from softland.sim.rotation import dcm_earth_to_body
from softland.sim.thrusters import action_from_thrust


class ThrustVectorControl:
    """``control(force (N, 3), truth) -> action (N, 6)`` (N, 7 with an RCS): rotate the body z axis towards the commanded
    force (a PD law on the attitude error, natural frequency ``bandwidth`` rad/s), then allocate:
    the torque first, the axial force within the thrust range that is left. ``told_of_failures``:
    a lander whose thruster is out (the truth says which) is allocated over the five that work
    (:class:`softland.control.allocation.FailedThrusterAllocation`); otherwise failures go unseen."""

    def __init__(self, env: VectorLanderEnv, bandwidth: float = 1.5, damping: float = 1.0, told_of_failures: bool = False):
        self.params, self.bandwidth, self.damping = env.params, bandwidth, damping
        self.lander = lander = env.scenario.lander
        self.t_min, self.t_max = lander.t_min, lander.t_max
        self.cos_cant = np.cos(np.deg2rad(lander.cant_deg))
        self.alloc = np.linalg.pinv(env.params.torque_matrix[:2])  # (6, 2): least-norm thrusts for (Mx, My)
        self.failure_alloc = FailedThrusterAllocation(lander) if told_of_failures else None

    def __call__(self, force: np.ndarray, truth: Truth) -> np.ndarray:
        return self.allocate(*self.command(force, truth), truth)

    def command(self, force: np.ndarray, truth: Truth) -> tuple[np.ndarray, np.ndarray]:
        """(body torque (N, 3), axial force (N,)) that turn the thrust axis towards ``force``."""
        s = truth.state
        m, q, w = s[:, MASS], s[:, QUAT], s[:, RATE]
        direction = force / np.linalg.norm(force, axis=1, keepdims=True)
        c_eb = dcm_earth_to_body(q)
        z_body = c_eb[:, 2, :]  # body z axis in the surface frame
        err_b = np.einsum("nij,nj->ni", c_eb, np.cross(z_body, direction))
        wn, zeta = self.bandwidth, self.damping
        torque = inertia(m, self.params) * (wn * wn * err_b - 2.0 * zeta * wn * w)
        return torque, np.maximum(np.einsum("ni,ni->n", force, z_body), 0.0)

    def thrusts(self, torque: np.ndarray, axial: np.ndarray, truth: Truth) -> np.ndarray:
        """The six thrusts (N, 6) for the roll and pitch ``torque`` first, ``axial`` within the range left."""
        delta = torque[:, 0:1] * self.alloc[:, 0] + torque[:, 1:2] * self.alloc[:, 1]  # alloc (Mx, My), no BLAS: see sim.rotation
        spread = delta.max(axis=1) - delta.min(axis=1)
        shrink = np.minimum(1.0, (self.t_max - self.t_min) / np.maximum(spread, 1e-12))
        delta *= shrink[:, None]
        mean = np.clip(axial / (6.0 * self.cos_cant), self.t_min - delta.min(axis=1), self.t_max - delta.max(axis=1))
        thrust = np.clip(mean[:, None] + delta, self.t_min, self.t_max)
        if self.failure_alloc is not None and truth.thruster_out.any():
            down = truth.thruster_out
            thrust[down] = self.failure_alloc(torque[down, :2], axial[down], truth.dispersed.failed[down])
        return thrust

    def allocate(self, torque: np.ndarray, axial: np.ndarray, truth: Truth) -> np.ndarray:
        """:meth:`thrusts` as the action (N, 6); with an RCS (N, 7), its couple giving the yaw torque,
        which the canted thrusters cannot."""
        action = action_from_thrust(self.thrusts(torque, axial, truth), self.lander)
        if self.lander.rcs.enabled:
            action = np.concatenate([action, np.clip(torque[:, 2:3] / self.lander.rcs.yaw_torque_nm, -1.0, 1.0)], axis=1)
        return action
