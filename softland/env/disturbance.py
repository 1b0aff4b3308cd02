"""What the lander's motion says its last action did not command: a disturbance observer computed
from the policy's own observations, as memory columns of the observation (``observation.disturbance``).

Each period, the body angular acceleration the lander met beyond what its last action commands on
the nominal lander (Eq. 5 with the nominal torque matrix G of Eq. 3 and inertia):
``dω/dt + (ω × Iω)/I - G T(a)/I``, from two observed rate vectors a period apart, the thrusts of
Eq. (39) for the previous action a, and the observed fuel fraction's mass (the wet mass where the
observation has none); low-passed over :data:`TIME_S`, as the observer controller's
(:class:`softland.control.observer.DisturbanceObserver`, which reads the true state instead). A
centre-of-mass offset, a misalignment, a thrust bias, a failed thruster or an actuation delay shows
in it. It uses nothing the policy could not compute from its observations and actions."""

from __future__ import annotations

import numpy as np

from softland.scenario import ScenarioConfig
from softland.sim.dynamics import LanderParams
from softland.sim.thrusters import thrust_from_action

TIME_S = 1.0  # s, the low-pass's time constant: the observer controller's observer_time_s
WIDTH = 3  # columns: roll, pitch and yaw angular acceleration, rad/s^2 (body axes)
RATES = slice(9, 12)  # Eq. (38)'s (p, q, r) in a frame


class DisturbanceEstimate:
    """The estimate of ``scenario``'s landers of nominal parameters ``params``. Its state is (N, 6)
    per lander: the estimate, then the rates of the last frame (:class:`~softland.env.state.LanderState`'s
    ``disturbance``)."""

    def __init__(self, scenario: ScenarioConfig, params: LanderParams, mass_column: int | None):
        self.lander, self.params, self.dt = scenario.lander, params, scenario.sim.dt
        self.gain = min(1.0, self.dt / TIME_S)
        self.mass_column = mass_column  # the fuel fraction's column of a frame, or None

    @staticmethod
    def empty(num_envs: int) -> np.ndarray:
        return np.zeros((num_envs, 2 * WIDTH))

    @staticmethod
    def begin(state: np.ndarray, mask, first: np.ndarray) -> None:
        """Landers of ``mask`` begin an episode whose first frames are ``first``: no estimate yet."""
        state[mask, :WIDTH] = 0.0
        state[mask, WIDTH:] = first[:, RATES]

    def update(self, state: np.ndarray, frame: np.ndarray, action: np.ndarray) -> np.ndarray:
        """The state after a period of ``action`` (N, act_dim, clipped) that led to ``frame`` (N, frame_dim)."""
        lander, k = self.lander, self.params.inertia_per_mass
        w0, w1 = state[:, WIDTH:], frame[:, RATES].astype(np.float64)
        if self.mass_column is None:
            m = np.full(len(frame), lander.wet_mass)
        else:
            m = lander.dry_mass + lander.fuel_mass * frame[:, self.mass_column].astype(np.float64)
        mid = 0.5 * (w0 + w1)
        torque = np.einsum("ij,nj->ni", self.params.torque_matrix, thrust_from_action(action[:, :6], lander))  # G T, Eq. (3)
        if action.shape[1] > 6:  # the RCS's yaw couple
            torque[:, 2] += action[:, 6] * lander.rcs.yaw_torque_nm
        met = (w1 - w0) / self.dt + np.cross(mid, k * mid) / k - torque / (m[:, None] * k)
        estimate = state[:, :WIDTH] + self.gain * (met - state[:, :WIDTH])
        return np.concatenate([estimate, w1], axis=1)
