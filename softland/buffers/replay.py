"""One replay buffer for DDPG, TD3 and SAC: preallocated, circular, uniform sampling."""

from __future__ import annotations

import numpy as np
import torch

from softland.agents.base import Batch


class ReplayBuffer:
    """Transitions (s, a, r, s', terminated) in float32 arrays of fixed ``capacity``.

    Sampling uses the buffer's own generator (seeded), so it is reproducible
    and independent of every other random stream.
    """

    def __init__(self, obs_dim: int, act_dim: int, capacity: int = 1_000_000, seed: int = 0):
        if capacity < 1:
            raise ValueError(f"capacity must be >= 1, got {capacity}")
        self.capacity = int(capacity)
        self.obs = np.zeros((capacity, obs_dim), dtype=np.float32)
        self.next_obs = np.zeros((capacity, obs_dim), dtype=np.float32)
        self.act = np.zeros((capacity, act_dim), dtype=np.float32)
        self.rew = np.zeros(capacity, dtype=np.float32)
        self.done = np.zeros(capacity, dtype=np.float32)
        self.ptr = 0
        self.size = 0
        self.rng = np.random.default_rng(seed)

    def __len__(self) -> int:
        return self.size

    @property
    def nbytes(self) -> int:
        return sum(a.nbytes for a in (self.obs, self.next_obs, self.act, self.rew, self.done))

    def add(self, obs, act, rew, next_obs, terminated) -> None:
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
        self.ptr = int((self.ptr + n) % self.capacity)
        self.size = min(self.size + n, self.capacity)

    def sample(self, batch_size: int) -> Batch:
        """A uniform minibatch (with replacement) from the filled slots."""
        if self.size == 0:
            raise ValueError("cannot sample from an empty replay buffer")
        idx = self.rng.integers(0, self.size, size=batch_size)
        return Batch(
            torch.from_numpy(self.obs[idx]),
            torch.from_numpy(self.act[idx]),
            torch.from_numpy(self.rew[idx]),
            torch.from_numpy(self.next_obs[idx]),
            torch.from_numpy(self.done[idx]),
        )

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
            "rng": self.rng.bit_generator.state,
        }

    def load_state_dict(self, state: dict) -> None:
        if state["capacity"] != self.capacity:
            raise ValueError(f"checkpoint buffer capacity {state['capacity']} != configured {self.capacity}")
        n = state["size"]
        for k in ("obs", "act", "rew", "next_obs", "done"):
            getattr(self, k)[:n] = state[k]
        self.ptr, self.size = state["ptr"], n
        self.rng.bit_generator.state = state["rng"]
