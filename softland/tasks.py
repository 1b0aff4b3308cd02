"""What a training run is trained on: the seam between the training loop and the world.

A :class:`Task` makes the batched training envs, evaluates a policy into an
:class:`Evaluation`, names the per-episode fields the episode log records, and says what a
policy file must carry to fly again. The loop in :mod:`softland.trainer` sees only this
interface, so the lander, any Gymnasium env and a user's own env train the same way.
"""

from __future__ import annotations

import copy
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from softland.env.outcome import Outcome
from softland.env.reward import REWARD_TERMS
from softland.env.vector import VectorLanderEnv, with_kernel
from softland.env.wrappers import EpisodeStatistics, GymnasiumVectorEnv
from softland.evaluate import gym_episodes, rollout_episodes
from softland.scenario import ScenarioConfig

Policy = Callable[[np.ndarray], np.ndarray]


@dataclass(frozen=True)
class Evaluation:
    """A deterministic evaluation: its score orders policies (success, then mean return)."""

    episodes: int
    mean_return: float
    success_rate: float | None = None  # tasks with a notion of success
    landing_error_median: float | None = None
    mean_length: float | None = None  # env steps an episode
    report: dict = field(default_factory=dict)  # the task's full report (the lander's Monte Carlo report)

    @property
    def score(self) -> tuple[float, float]:
        return (self.success_rate if self.success_rate is not None else 0.0, self.mean_return)


class Task:
    """Base of every task; subclasses fill in the four methods."""

    name: str
    episode_fields: tuple[str, ...] = ()  # extra columns of episodes.csv

    def make_env(self, num_envs: int):
        """The batched training env, wrapped so that ``info`` carries episode totals."""
        raise NotImplementedError

    def evaluate(self, policy: Policy, episodes: int, seed: int) -> Evaluation:
        raise NotImplementedError

    def episode_values(self, info: dict, i: int) -> list:
        """The ``episode_fields`` of env ``i``'s episode that ended in this step."""
        return []

    def landed(self, info: dict, i: int) -> bool | None:
        """Whether env ``i``'s episode ended in success (None: the task has no success)."""
        return None

    def policy_metadata(self) -> dict:
        """What a policy file records to fly again: ``scenario`` (lander) and ``gym_env``."""
        return {"scenario": None, "gym_env": None}

    def close(self) -> None:
        """Release what the task's envs hold outside this process (the lander's plan workers)."""


class LanderTask(Task):
    """The paper's landing task on ``scenario``; evaluations are the batched Monte Carlo report."""

    name = "lander"
    episode_fields = ("outcome", *(f"reward_{k}" for k in REWARD_TERMS))

    def __init__(self, scenario: ScenarioConfig, plan_workers: int = 0, plan_memo: dict | None = None):
        self.scenario = scenario
        # the precision task's plans by start: shared with the runs that fly the same landers (``plan_memo``,
        # a study's or a sweep's PlanCache) for training and evaluation; else the evaluation landers', solved once a run
        self.shared_plans = plan_memo
        self.plan_memo: dict = plan_memo if plan_memo is not None else {}
        self.plan_workers = plan_workers
        self.planner = None  # with plan_workers: the pool that solves the training landers' next plans

    def make_env(self, num_envs: int):
        if self.plan_workers and self.planner is None:
            from softland.env.planning import PlanPool

            self.planner = PlanPool(self.scenario, self.plan_workers)
        return EpisodeStatistics(VectorLanderEnv(num_envs, self.scenario, planner=self.planner, plan_memo=self.shared_plans))

    def evaluate(self, policy: Policy, episodes: int, seed: int) -> Evaluation:
        from softland.evaluate import run_episodes, summarize_landings

        flown = run_episodes(self.scenario, lambda env: policy, episodes, seed, plan_memo=self.plan_memo)
        rep = summarize_landings(flown)
        return Evaluation(episodes, rep["episode_return"]["mean"], rep["success_rate"], rep["landing_error_m"]["median"],
                          float(np.mean(flown["episode_length"])), rep)

    def episode_values(self, info: dict, i: int) -> list:
        terms = info["episode_reward_terms"]
        return [int(info["outcome"][i]), *(float(terms[k][i]) for k in REWARD_TERMS)]

    def landed(self, info: dict, i: int) -> bool:
        return int(info["outcome"][i]) == Outcome.LANDED

    def policy_metadata(self) -> dict:
        # the task, not how this machine computed it: a policy flies with any kernel (the run's config.yaml names the one that trained it)
        return {"scenario": with_kernel(self.scenario, "auto"), "gym_env": None}

    def close(self) -> None:
        if self.planner is not None:
            self.planner.close()
            self.planner = None


class GymTask(Task):
    """Any Gymnasium env with Box spaces (``env_id``); an evaluation flies one env per seed."""

    def __init__(self, env_id: str):
        self.name = env_id

    def make_env(self, num_envs: int):
        return EpisodeStatistics(GymnasiumVectorEnv(self.name, num_envs))

    def evaluate(self, policy: Policy, episodes: int, seed: int) -> Evaluation:
        return _evaluation(gym_episodes(self.name, policy, episodes, seed))

    def policy_metadata(self) -> dict:
        return {"scenario": None, "gym_env": self.name}


class EnvTask(Task):
    """A user's own batched env object; an evaluation flies a copy of it, so training goes on
    undisturbed (and resumes exactly)."""

    name = "custom"

    def __init__(self, env):
        self.env = env

    def make_env(self, num_envs: int):
        return EpisodeStatistics(self.env)

    def evaluate(self, policy: Policy, episodes: int, seed: int) -> Evaluation:
        return _evaluation(rollout_episodes(copy.deepcopy(self.env), policy, episodes, seed))


def _evaluation(episodes: list[tuple[float, int]]) -> Evaluation:
    """The evaluation of a task without a notion of success: its returns and lengths."""
    returns, lengths = np.array([r for r, _ in episodes]), np.array([n for _, n in episodes])
    return Evaluation(len(episodes), float(returns.mean()), mean_length=float(lengths.mean()),
                      report={"episodes": len(episodes), "episode_return": {"mean": float(returns.mean()), "median": float(np.median(returns))}})


def make_task(cfg, plan_memo: dict | None = None) -> Task:
    """The task of a :class:`~softland.runconfig.RunConfig`: the lander (``plan_memo``: see
    :class:`LanderTask`), or its Gymnasium env."""
    return GymTask(cfg.gym_env) if cfg.gym_env is not None else LanderTask(cfg.env, cfg.train.plan_workers, plan_memo)
