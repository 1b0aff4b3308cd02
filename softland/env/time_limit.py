"""The time limit as a layer after the step: an episode still flying when its clock reaches T_f
ends there (:data:`~softland.env.outcome.Outcome.TIMEOUT`). ``sim.timeout: truncate`` truncates it
(the values bootstrap); ``fail`` terminates it as a failed landing, charged eta (Eq. 33's crash term)."""

from __future__ import annotations

import numpy as np

from softland.env.outcome import Outcome
from softland.env.reward import REWARD_TERMS
from softland.env.state import StepOutput
from softland.scenario import ScenarioConfig


class TimeLimit:
    """The time limit of ``scenario``'s episodes."""

    def __init__(self, scenario: ScenarioConfig):
        self.t_final = scenario.sim.t_final - 1e-9  # the first period k with k dt >= T_f ends it (outcome.episode_steps)
        self.fail, self.eta = scenario.sim.timeout == "fail", scenario.reward.crash

    def __call__(self, time: np.ndarray, out: StepOutput) -> StepOutput:
        """``out`` with the episodes at their time limit (``time``: each lander's clock after the step) ended."""
        if time.max() < self.t_final:  # (nearly every step: one comparison)
            return out
        end = out.end
        limit = (end.outcome == Outcome.RUNNING) & (time >= self.t_final)
        if not limit.any():
            return out
        outcome = np.where(limit, np.int8(Outcome.TIMEOUT), end.outcome)
        if not self.fail:
            return out._replace(end=end._replace(outcome=outcome, truncated=end.truncated | limit))
        terms = dict(out.terms)
        terms["crash"] = np.where(limit, self.eta, terms["crash"])  # a running lander's crash term was 0
        reward = np.where(limit, sum(terms[k] for k in REWARD_TERMS), out.reward)  # summed in the step's order, as it sums
        return out._replace(reward=reward, terms=terms, end=end._replace(outcome=outcome, failed=end.failed | limit,
                                                                           terminated=end.terminated | limit))
