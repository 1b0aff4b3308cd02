"""DDPG, TD3 and SAC written from scratch (Section 2.2), sharing one interface."""

from typing import NamedTuple

import torch

from softland.agents.base import Agent, Batch
from softland.agents.ddpg import DDPG, DDPGConfig
from softland.agents.sac import SAC, SACConfig
from softland.agents.td3 import TD3, TD3Config


class Algorithm(NamedTuple):
    agent: type[Agent]
    config: type  # the agent's config dataclass


ALGORITHMS: dict[str, Algorithm] = {
    "ddpg": Algorithm(DDPG, DDPGConfig),
    "td3": Algorithm(TD3, TD3Config),
    "sac": Algorithm(SAC, SACConfig),
}


def make_agent(algo: str, obs_dim: int, act_dim: int, cfg, seed: int, device="cpu") -> Agent:
    """Build agent ``algo`` with its config dataclass ``cfg``, its networks on ``device``."""
    if algo not in ALGORITHMS:
        raise ValueError(f"unknown algorithm {algo!r}; choose one of {sorted(ALGORITHMS)}")
    return ALGORITHMS[algo].agent(obs_dim, act_dim, cfg, seed, device)


def resolve_device(name: str) -> torch.device:
    """``cpu``, ``cuda`` (refused where torch sees no GPU) or ``auto`` (cuda if there is one)."""
    if name not in ("cpu", "cuda", "auto"):
        raise ValueError(f"--device must be cpu, cuda or auto, got {name!r}")
    if name == "auto":
        name = "cuda" if torch.cuda.is_available() else "cpu"
    if name == "cuda" and not torch.cuda.is_available():
        raise ValueError("--device cuda: torch sees no CUDA GPU here (this torch build: " + torch.__version__ + ")")
    return torch.device(name)


__all__ = ["ALGORITHMS", "Algorithm", "Agent", "Batch", "DDPG", "DDPGConfig", "SAC", "SACConfig", "TD3", "TD3Config", "make_agent", "resolve_device"]
