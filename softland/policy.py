"""Trained policies as small standalone files: the actor, its config and its scenario.

    policy = load_policy("results/policies/sac_seed0.pt")   # or a run directory
    action = policy(obs)                                    # (N, obs_dim) -> (N, act_dim) in [-1, 1]
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from softland.agents import ALGORITHMS
from softland.agents.base import deterministic_actions
from softland.checkpoint import CheckpointError, load_file, save_file
from softland.config import ConfigError, from_dict, to_dict
from softland.scenario import ScenarioConfig

POLICY_FORMAT = "softland-policy"


def save_policy(actor: torch.nn.Module, algo: str, agent_cfg, obs_dim: int, act_dim: int, scenario, gym_env, path) -> None:
    """Write ``actor`` (an agent's, or an average of its weights) with what rebuilds it."""
    save_file(
        path,
        POLICY_FORMAT,
        {
            "algo": algo,
            "agent": to_dict(agent_cfg),
            "obs_dim": obs_dim,
            "act_dim": act_dim,
            "scenario": to_dict(scenario) if scenario is not None else None,
            "gym_env": gym_env,
            "actor": {k: v.cpu() for k, v in actor.state_dict().items()},  # a policy file loads anywhere
        },
    )


def _layout(scenario: ScenarioConfig) -> str:
    """The optional blocks of a scenario's observation, in their order (``observation.*``), and its frames where more than one."""
    from softland.env.observation import observation_blocks

    frames = scenario.observation.history
    return ", ".join(observation_blocks(scenario) + ((f"{frames} frames",) if frames > 1 else ()))


class LoadedPolicy:
    """Deterministic policy: obs (N, obs_dim) -> action (N, act_dim) in [-1, 1]."""

    def __init__(self, actor: torch.nn.Module, algo: str, scenario: ScenarioConfig | None, gym_env: str | None,
                 obs_dim: int, act_dim: int, path: Path | None = None):
        self.actor, self.algo, self.scenario, self.gym_env = actor, algo, scenario, gym_env
        self.obs_dim, self.act_dim, self.path = obs_dim, act_dim, path

    def check_scenario(self, scenario: ScenarioConfig) -> None:
        """Refuse to fly this policy on ``scenario`` unless its observations and actions fit."""
        from softland.env.observation import observation_dim
        from softland.env.vector import action_dim

        what = f"the Gymnasium env {self.gym_env}" if self.gym_env else "the lander"
        obs, act = observation_dim(scenario), action_dim(scenario)
        if self.gym_env or (self.obs_dim, self.act_dim) != (obs, act):
            raise CheckpointError(
                f"{self.path or 'the policy'} was trained on {what} with {self.obs_dim} observations and {self.act_dim} actions; "
                f"this scenario gives {obs} observations and takes {act} actions"
            )
        if self.scenario is not None and _layout(self.scenario) != _layout(scenario):  # same size, other meaning
            raise CheckpointError(
                f"{self.path or 'the policy'} was trained observing {_layout(self.scenario) or 'Eq. (38) alone'}; "
                f"this scenario's observation has {_layout(scenario) or 'Eq. (38) alone'}"
            )

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        """Actions in [-1, 1]: (N, act_dim) for observations (N, obs_dim), (act_dim,) for one (obs_dim,)."""
        obs = np.asarray(obs, dtype=np.float32)
        if obs.ndim not in (1, 2) or obs.shape[-1] != self.obs_dim:
            raise ValueError(self._wrong_size(obs.shape))
        action = deterministic_actions(self.actor, obs.reshape(-1, self.obs_dim))
        return action[0] if obs.ndim == 1 else action

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = True):
        """Stable-Baselines3's ``predict``: ``(action, None)`` as NumPy, for one observation or a batch.
        ``state`` and ``episode_start`` are SB3's recurrent arguments, unused: the actor has no memory."""
        if not deterministic:
            raise ValueError("a policy file keeps the deterministic actor only: call predict(obs, deterministic=True)")
        return self(observation), None

    def make_env(self, render_mode: str | None = None):
        """The Gymnasium env this policy was trained on: ``softland/Lander6DOF-v0`` with its scenario and
        that scenario's time limit (T_f / dt steps), or its own Gymnasium id."""
        try:
            import gymnasium as gym  # softland's import registered the lander's id
        except ImportError:
            raise ImportError("policy.make_env() needs Gymnasium: pip install 'softland-rl[gym]'") from None

        if self.gym_env is not None:
            return gym.make(self.gym_env, render_mode=render_mode)
        return gym.make("softland/Lander6DOF-v0", scenario=self.scenario, render_mode=render_mode)

    def _wrong_size(self, shape) -> str:
        trained = (f"the Gymnasium env {self.gym_env}" if self.gym_env else
                   f"a scenario observing {_layout(self.scenario) or 'Eq. (38) alone'}" if self.scenario is not None else "its env")
        return (f"{self.path or 'the policy'} takes observations of {self.obs_dim} values (trained on {trained}), got an array of shape "
                f"{tuple(shape)}; fly it on policy.make_env(), or pass scenario=policy.scenario to gymnasium.make")


def load_policy(path: str | Path) -> LoadedPolicy:
    """Load a policy file, ``policy.pt`` inside a run directory, or a committed policy by its name
    in :mod:`softland.zoo` (``sac-precision_seed0``) where no file of that name exists."""
    path = Path(path)
    if not path.exists() and len(path.parts) == 1 and path.suffix == "":
        from softland.zoo import cards, load

        if path.name in cards():
            return load(path.name)
    if path.is_dir():
        path = path / "policy.pt"
    data = load_file(path, POLICY_FORMAT)
    algo = data.get("algo")
    dims = (data.get("obs_dim"), data.get("act_dim"))
    if not all(isinstance(d, int) and 1 <= d <= 100_000 for d in dims):
        raise CheckpointError(f"{path}: implausible observation and action sizes {dims}")
    if not isinstance(algo, str) or algo not in ALGORITHMS:
        raise CheckpointError(f"{path}: unknown algorithm {algo!r}")
    try:
        cfg = from_dict(ALGORITHMS[algo].config, data["agent"], "agent")
        scenario = from_dict(ScenarioConfig, data["scenario"], "scenario") if data["scenario"] is not None else None
        build = lambda: ALGORITHMS[algo].agent.actor_network(data["obs_dim"], data["act_dim"], cfg, torch.Generator().manual_seed(0))  # noqa: E731
        with torch.device("meta"):  # the shapes the config implies, allocated nowhere: a file may not ask for gigabytes
            wanted = {k: tuple(v.shape) for k, v in build().state_dict().items()}
        given = {k: tuple(v.shape) for k, v in data["actor"].items()} if isinstance(data["actor"], dict) else None
        if given != wanted:
            odd = sorted(set(wanted.items()) ^ set((given or {}).items()))[:2]
            raise CheckpointError(f"{path}: its actor's tensors do not match its agent config (first differences: {odd})")
        # a generator of its own: loading a policy leaves torch's global RNG as it was
        actor = build()
        actor.load_state_dict(data["actor"])
    except (ConfigError, KeyError, RuntimeError, TypeError, ValueError) as e:
        raise CheckpointError(f"{path}: cannot rebuild the policy ({e})") from None
    actor.eval()
    return LoadedPolicy(actor, algo, scenario, data.get("gym_env"), data["obs_dim"], data["act_dim"], path)
