"""A tiny continuous-control task for learning tests: drive a 1-D double integrator to the origin."""

import numpy as np


class DoubleIntegrator:
    """x'' = u, u in [-1, 1]; reward -(x^2 + 0.1 v^2 + 0.01 u^2); 40 steps of 0.1 s from x0 ~ U(-1, 1)."""

    obs_dim, act_dim, horizon, dt = 2, 1, 40, 0.1

    def __init__(self, num_envs: int = 1):
        self.num_envs = num_envs
        self.x = np.zeros((num_envs, 2))
        self.t = np.zeros(num_envs, dtype=np.int64)
        self.rng = np.random.default_rng(0)

    def _reset(self, mask):
        n = int(mask.sum())
        self.x[mask] = np.stack([self.rng.uniform(-1, 1, n), np.zeros(n)], 1)
        self.t[mask] = 0

    def reset(self, seed=None):
        self.rng = np.random.default_rng(seed)
        self._reset(np.ones(self.num_envs, dtype=bool))
        return self.x.astype(np.float32), {}

    def step(self, action):
        u = np.clip(np.asarray(action, dtype=np.float64)[:, 0], -1, 1)
        pos, vel = self.x[:, 0], self.x[:, 1]
        reward = -(pos**2 + 0.1 * vel**2 + 0.01 * u**2)
        self.x = np.stack([pos + self.dt * vel, vel + self.dt * u], 1)
        self.t += 1
        truncated = self.t >= self.horizon
        terminated = np.zeros(self.num_envs, dtype=bool)
        obs = self.x.astype(np.float32)
        info = {}
        if truncated.any():
            info["final_obs"] = obs.copy()
            self._reset(truncated)
            obs = self.x.astype(np.float32)
        return obs, reward, terminated, truncated, info

    def state_dict(self):
        return {"x": self.x.copy(), "t": self.t.copy(), "rng": self.rng.bit_generator.state}

    def load_state_dict(self, d):
        self.x, self.t = d["x"].copy(), d["t"].copy()
        self.rng.bit_generator.state = d["rng"]


def mean_return(policy, episodes: int = 20, seed: int = 123) -> float:
    env = DoubleIntegrator(episodes)
    obs, _ = env.reset(seed=seed)
    total = np.zeros(episodes)
    for _ in range(env.horizon):
        obs, r, _, _, _ = env.step(policy(obs))
        total += r
    return float(total.mean())
