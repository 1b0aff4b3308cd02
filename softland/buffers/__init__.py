"""The replay buffer shared by all agents."""

from softland.buffers.replay import ReplayBuffer

__all__ = ["ReplayBuffer"]
