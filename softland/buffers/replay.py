"""One replay buffer for DDPG, TD3 and SAC: preallocated, circular, uniform sampling,
with optional n-step returns (Sutton & Barto, Section 7.1)."""

from __future__ import annotations

import numpy as np
import torch

from softland.agents.base import Batch


class ReplayBuffer:
    """Transitions (s, a, r, s', terminated) in float32 arrays of fixed ``capacity``.

    Sampling uses the buffer's own generator (seeded), so it is reproducible
    and independent of every other random stream.

    With ``n_step`` > 1 a sampled transition of step t becomes
    (s_t, a_t, sum_{j<k} gamma^j r_{t+j}, s_{t+k}, terminated_{t+k-1}) with discount gamma^k,
    k <= n cut short where the episode ends or the newest stored step is reached. The rows
    of one env are ``num_envs`` apart, as the trainer adds one row per env and step.
    """

    def __init__(self, obs_dim: int, act_dim: int, capacity: int = 1_000_000, seed: int = 0,
                 n_step: int = 1, gamma: float = 0.99, num_envs: int = 1):
        if capacity < 1:
            raise ValueError(f"capacity must be >= 1, got {capacity}")
        if n_step < 1:
            raise ValueError(f"n_step must be >= 1, got {n_step}")
        self.n_step, self.gamma, self.num_envs = int(n_step), float(gamma), int(num_envs)
        self.capacity = int(capacity)
        self.obs = np.zeros((capacity, obs_dim), dtype=np.float32)
        self.next_obs = np.zeros((capacity, obs_dim), dtype=np.float32)
        self.act = np.zeros((capacity, act_dim), dtype=np.float32)
        self.rew = np.zeros(capacity, dtype=np.float32)
        self.done = np.zeros(capacity, dtype=np.float32)
        self.end = np.zeros(capacity, dtype=bool)  # terminated or truncated: an n-step window stops here
        self.ptr = 0
        self.size = 0
        self.rng = np.random.default_rng(seed)

    def __len__(self) -> int:
        return self.size

    @property
    def nbytes(self) -> int:
        return sum(a.nbytes for a in (self.obs, self.next_obs, self.act, self.rew, self.done, self.end))

    def add(self, obs, act, rew, next_obs, terminated, truncated=None) -> None:
        """Store a batch of N transitions (leading axis N), wrapping around at capacity."""
        n = len(rew)
        if n > self.capacity:
            raise ValueError(f"cannot add {n} transitions to a buffer of capacity {self.capacity}")
        idx = (self.ptr + np.arange(n)) % self.capacity
        self.obs[idx] = obs
        self.act[idx] = act
        self.rew[idx] = rew
        self.next_obs[idx] = next_obs
        self.done[idx] = terminated
        self.end[idx] = np.asarray(terminated, dtype=bool) | (False if truncated is None else np.asarray(truncated, dtype=bool))
        self.ptr = int((self.ptr + n) % self.capacity)
        self.size = min(self.size + n, self.capacity)

    def sample(self, batch_size: int) -> Batch:
        """A uniform minibatch (with replacement) from the filled slots."""
        if self.size == 0:
            raise ValueError("cannot sample from an empty replay buffer")
        idx = self.rng.integers(0, self.size, size=batch_size)
        if self.n_step > 1:
            rew, next_obs, done, discount = self._n_step(idx)
        else:
            rew, next_obs, done, discount = self.rew[idx], self.next_obs[idx], self.done[idx], None
        return Batch(
            torch.from_numpy(self.obs[idx]),
            torch.from_numpy(self.act[idx]),
            torch.from_numpy(rew),
            torch.from_numpy(next_obs),
            torch.from_numpy(done),
            None if discount is None else torch.from_numpy(discount),
        )

    def _n_step(self, idx: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(return, s_{t+k}, terminated_{t+k-1}, gamma^k) of the n-step windows starting at ``idx``."""
        n = self.n_step
        offsets = np.arange(n) * self.num_envs
        rows = (idx[:, None] + offsets) % self.capacity  # (B, n): this env's next n steps
        newest = (self.ptr - 1 - idx) % self.capacity  # rows stored after idx, oldest first
        alive = offsets[None, :] <= newest[:, None]
        alive[:, 1:] &= np.cumprod(~self.end[rows[:, :-1]], axis=1).astype(bool)
        k = alive.sum(axis=1)  # >= 1: row idx itself
        ret = (self.rew[rows].astype(np.float64) * alive * self.gamma ** np.arange(n)).sum(axis=1)
        last = rows[np.arange(len(idx)), k - 1]
        return ret.astype(np.float32), self.next_obs[last], self.done[last], (self.gamma ** k).astype(np.float32)

    def state_dict(self) -> dict:
        """The filled part of the buffer, its position and its generator's state."""
        n = self.size
        return {
            "capacity": self.capacity,
            "ptr": self.ptr,
            "size": n,
            "obs": self.obs[:n].copy(),
            "act": self.act[:n].copy(),
            "rew": self.rew[:n].copy(),
            "next_obs": self.next_obs[:n].copy(),
            "done": self.done[:n].copy(),
            "end": self.end[:n].copy(),
            "rng": self.rng.bit_generator.state,
        }

    def load_state_dict(self, state: dict) -> None:
        if state["capacity"] != self.capacity:
            raise ValueError(f"checkpoint buffer capacity {state['capacity']} != configured {self.capacity}")
        n = state["size"]
        for k in ("obs", "act", "rew", "next_obs", "done"):
            getattr(self, k)[:n] = state[k]
        self.end[:n] = state.get("end", state["done"][:n] > 0)  # checkpoints from before n-step: no truncations kept
        self.ptr, self.size = state["ptr"], n
        self.rng.bit_generator.state = state["rng"]
