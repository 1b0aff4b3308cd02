"""Navigation noise as a layer after the step: the policy observes Eq. (38) of the state its
navigation reports (``dispersions.nav_noise``: this control period's Gaussian error on position,
velocity, attitude and rates), while the dynamics, the ending and the reward keep the true state.

The step computes Eq. (38) of the true state, which its ending and reward use; this layer replaces
it by the navigation's, through the step's own observation (:meth:`softland.env.kernel.KernelStep.observe`,
which gives each reset's first observation too). A sensor model is this layer and the kernel's
``_navigation``."""

from __future__ import annotations

import numpy as np

from softland.env.state import LanderState, StepOutput
from softland.scenario import ScenarioConfig


class Navigation:
    """The navigation layer of ``scenario``'s landers, observing through ``step`` (a
    :class:`~softland.env.kernel.KernelStep`)."""

    def __init__(self, scenario: ScenarioConfig, step):
        n = scenario.dispersions.nav_noise
        self.noisy, self.step = any((n.position_m, n.velocity_mps, n.attitude_deg, n.rate_dps)), step

    def __call__(self, state: LanderState, out: StepOutput) -> StepOutput:
        """``out`` with the observation of ``state`` (after the step) as its navigation reports it."""
        if not self.noisy:
            return out
        return out._replace(obs=self.step.observe(state.body, state.time, np.arange(state.time.shape[0]), state.plan, state.dispersed))
