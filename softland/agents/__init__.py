"""DDPG, TD3 and SAC written from scratch (Section 2.2), sharing one interface."""

from typing import NamedTuple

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


def make_agent(algo: str, obs_dim: int, act_dim: int, cfg, seed: int) -> Agent:
    """Build agent ``algo`` with its config dataclass ``cfg``."""
    if algo not in ALGORITHMS:
        raise ValueError(f"unknown algorithm {algo!r}; choose one of {sorted(ALGORITHMS)}")
    return ALGORITHMS[algo].agent(obs_dim, act_dim, cfg, seed)


__all__ = ["ALGORITHMS", "Algorithm", "Agent", "Batch", "DDPG", "DDPGConfig", "SAC", "SACConfig", "TD3", "TD3Config", "make_agent"]
