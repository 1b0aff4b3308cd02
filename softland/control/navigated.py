"""A classical controller flown on what its navigation reports instead of the truth (issue 34): the
fair anchor for a learned policy, which sees only its observation.

The state is rebuilt from the observation's first frame (Eq. 38 with ``observation.position`` and
``observation.mass``): the position, attitude and rates as observed, the velocity
``C_e^b' dv_b + v_ref(r)`` (Eq. 38 inverted), the mass from the fuel fraction and the nominal dry mass
(a drawn wet mass is not known). The position goes through a constant-gain filter, ``r <- r + v dt``
then ``r <- r + gain (r_nav - r)``: the navigation's position noise is white and its velocity's ten
times smaller per period (``dispersions.nav_noise``), and the observer's braking curve is steep at the
ground. What the controller is told besides the state (time, episode starts, a failed thruster) is the
truth's, as it is for the truth-reading rows; so is the state of the recovery guidance
(:mod:`softland.control.recovery`) a lander told of a failed thruster switches to, which reads the truth
(the robustness table's engine-out columns have no navigation noise, so there the two agree).
"""

from __future__ import annotations

import numpy as np

from softland.config import ConfigError
from softland.control.privileged import Privileged
from softland.env.observation import OBS_DIM
from softland.env.reference import reference_velocity
from softland.env.truth import Truth
from softland.env.vector import VectorLanderEnv
from softland.sim.dynamics import MASS, POS, QUAT, RATE, VEL
from softland.sim.rotation import dcm_earth_to_body

POSITION_GAIN = 0.1  # of the filter: 89/100 validation landers under nominal.yaml unfiltered, 94 filtered (docs/experiments-log.md)


class NavigatedState:
    """``state(obs, truth) -> (N, 14)``: the state the navigation of ``env``'s landers reports, position filtered."""

    def __init__(self, env: VectorLanderEnv, gain: float = POSITION_GAIN):
        sc = env.scenario
        for key in ("position", "mass"):
            if not getattr(sc.observation, key):
                raise ConfigError(f"observation.{key}", "a controller flown on its navigation rebuilds the state from the observation: "
                                  "it must be true")
        if sc.reference.mode == "optimal":  # dv_b is then about each lander's plan, which this does not rebuild
            raise ConfigError("reference.mode", "a controller flown on its navigation rebuilds the velocity from Eq. (38) about "
                              "the Eq. (31) field or a constant reference, not a plan: got 'optimal'")
        self.scenario, self.gain, self.dt = sc, gain, sc.sim.dt
        self.filtered = np.zeros((env.num_envs, 3))
        self.velocity = np.zeros((env.num_envs, 3))  # the last period's, for the filter's prediction

    def reported(self, obs: np.ndarray) -> np.ndarray:
        """The state the first frame of ``obs`` reports, unfiltered."""
        sc, lander = self.scenario, self.scenario.lander
        s = np.empty((len(obs), MASS + 1))
        s[:, POS] = obs[:, OBS_DIM : OBS_DIM + 3] * sc.observation.position_scale
        s[:, QUAT], s[:, RATE] = obs[:, 12:16], obs[:, 9:12]
        s[:, MASS] = obs[:, OBS_DIM + 3] * lander.fuel_mass + lander.dry_mass
        s[:, VEL] = np.einsum("nji,nj->ni", dcm_earth_to_body(s[:, QUAT]), obs[:, 0:3]) + reference_velocity(s[:, POS], sc.reference)
        return s

    def __call__(self, obs: np.ndarray, truth: Truth) -> np.ndarray:
        s = self.reported(obs)
        start = truth.episode_start
        self.filtered += 0.5 * (self.velocity + s[:, VEL]) * self.dt
        self.filtered += self.gain * (s[:, POS] - self.filtered)
        self.filtered[start] = s[start][:, POS]
        self.velocity = s[:, VEL].copy()
        s[:, POS] = self.filtered
        return s


class Navigated(Privileged):
    """``controller`` (a :class:`Privileged` one, built for ``env``) handed the state :class:`NavigatedState` reports."""

    def __init__(self, env: VectorLanderEnv, controller: Privileged, gain: float = POSITION_GAIN):
        self.navigation, self.inner = NavigatedState(env, gain), controller

    @property
    def sent(self):
        """The inner controller's commands as sent (a flier that perturbs them writes into these)."""
        return self.inner.sent

    def __call__(self, obs: np.ndarray, truth: Truth) -> np.ndarray:
        return self.inner(obs, truth._replace(state=self.navigation(obs, truth)))
