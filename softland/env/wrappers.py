"""Layers over any batched env (``num_envs``, ``obs_dim``, ``act_dim``, ``reset``, ``step``).

:class:`EpisodeStatistics` is the one owner of episode totals: the lander's MDP, the
Gymnasium adapter and a user's own env all get their episode return, length and reward
terms from it, the way Gymnasium's ``RecordEpisodeStatistics`` and Brax's training
wrappers layer bookkeeping over a pure step. :class:`GymnasiumVectorEnv` goes the other way:
any Gymnasium env with Box spaces behind the batched interface.
"""

from __future__ import annotations

import numpy as np


class EpisodeStatistics:
    """At an episode end ``info`` gains ``episode_return``, ``episode_length`` (N,) and, when the
    env reports ``reward_terms``, ``episode_reward_terms`` {term: (N,)}; only the entries of
    landers whose episode ended are meaningful."""

    def __init__(self, env):
        self.env = env
        self.num_envs, self.obs_dim, self.act_dim = env.num_envs, env.obs_dim, env.act_dim
        self.episode_return = np.zeros(self.num_envs)
        self.episode_length = np.zeros(self.num_envs, dtype=np.int64)
        self.reward_terms: dict[str, np.ndarray] = {}

    def reset(self, seed: int | None = None):
        self.episode_return[:] = 0.0
        self.episode_length[:] = 0
        self.reward_terms = {k: np.zeros_like(v) for k, v in self.reward_terms.items()}
        return self.env.reset(seed=seed)

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        self.episode_return += reward
        self.episode_length += 1
        for k, v in info.get("reward_terms", {}).items():
            self.reward_terms.setdefault(k, np.zeros(self.num_envs))
            self.reward_terms[k] += v
        done = terminated | truncated
        if done.any():
            info = {**info, "episode_return": self.episode_return.copy(), "episode_length": self.episode_length.copy()}
            if self.reward_terms:
                info["episode_reward_terms"] = {k: v.copy() for k, v in self.reward_terms.items()}
            self.episode_return[done] = 0.0
            self.episode_length[done] = 0
            for v in self.reward_terms.values():
                v[done] = 0.0
        return obs, reward, terminated, truncated, info

    @property
    def resumable(self) -> bool:
        """Whether the env below can be saved and restored exactly (``state_dict``)."""
        return hasattr(self.env, "state_dict")

    def state_dict(self) -> dict:
        return {"env": self.env.state_dict() if self.resumable else None, "episode_return": self.episode_return.copy(),
                "episode_length": self.episode_length.copy(), "reward_terms": {k: v.copy() for k, v in self.reward_terms.items()}}

    def load_state_dict(self, state: dict) -> None:
        self.env.load_state_dict(state["env"])
        self.episode_return, self.episode_length = state["episode_return"].copy(), state["episode_length"].copy()
        self.reward_terms = {k: v.copy() for k, v in state["reward_terms"].items()}


class GymnasiumVectorEnv:
    """Any Gymnasium env with Box spaces behind the batched interface (actions in [-1, 1])."""

    def __init__(self, env_id: str, num_envs: int):
        import gymnasium as gym
        from gymnasium.vector import AutoresetMode

        self.env = gym.make_vec(
            env_id, num_envs=num_envs, vectorization_mode="sync", vector_kwargs={"autoreset_mode": AutoresetMode.SAME_STEP}
        )
        obs_space, act_space = self.env.single_observation_space, self.env.single_action_space
        if not isinstance(obs_space, gym.spaces.Box) or not isinstance(act_space, gym.spaces.Box):
            raise ValueError(f"{env_id}: softland's agents need Box observation and action spaces")
        self.num_envs = num_envs
        self.obs_dim = int(np.prod(obs_space.shape))
        self.act_dim = int(np.prod(act_space.shape))
        self.low, self.high = act_space.low.astype(np.float64), act_space.high.astype(np.float64)

    def reset(self, seed: int | None = None):
        obs, _ = self.env.reset(seed=seed)
        return obs.reshape(self.num_envs, -1).astype(np.float32), {}

    def step(self, action: np.ndarray):
        scaled = self.low + 0.5 * (np.clip(action, -1, 1) + 1.0) * (self.high - self.low)
        obs, reward, terminated, truncated, infos = self.env.step(scaled.reshape((self.num_envs, *self.env.single_action_space.shape)))
        obs = obs.reshape(self.num_envs, -1).astype(np.float32)
        info = {}
        done = terminated | truncated
        if done.any():
            final = obs.copy()
            for i in np.flatnonzero(done):
                final[i] = np.asarray(infos["final_obs"][i], dtype=np.float32).reshape(-1)
            info["final_obs"] = final
        return obs, np.asarray(reward, dtype=np.float64), terminated, truncated, info
