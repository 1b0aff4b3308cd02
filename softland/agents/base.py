"""What every agent offers the trainer and the evaluator, and the pieces they share."""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import torch
from torch import nn

from softland.config import check, check_bounds


class Batch(NamedTuple):
    """A minibatch of transitions (s, a, r, s', d); d = 1 where the episode terminated.

    ``discount``: per-transition gamma^k of n-step returns (None: one step, the config's gamma).
    """

    obs: torch.Tensor
    act: torch.Tensor
    rew: torch.Tensor
    next_obs: torch.Tensor
    done: torch.Tensor
    discount: torch.Tensor | None = None

    def to(self, device: torch.device) -> Batch:
        return Batch(*(None if t is None else t.to(device, non_blocking=True) for t in self))


@dataclass(frozen=True)
class OffPolicyConfig:
    """What every agent's config has. Fig. 4 fixes the networks and Tables 2-4 the learning
    rates and rho (each algorithm's config sets its own defaults); gamma and the batch size
    are unstated in the paper (docs/paper-notes.md)."""

    hidden: tuple[int, ...] = (200, 200, 200)
    actor_lr: float = 1e-3
    critic_lr: float = 1e-3
    polyak: float = 0.995
    gamma: float = 0.99
    batch_size: int = 256

    def __post_init__(self):
        check(len(self.hidden) > 0 and all(h > 0 for h in self.hidden), "hidden", "need positive layer sizes")
        check(self.actor_lr > 0, "actor_lr", "must be > 0")
        check(self.critic_lr > 0, "critic_lr", "must be > 0")
        check(0.0 <= self.polyak < 1.0, "polyak", "must be in [0, 1)")
        check(0.0 <= self.gamma <= 1.0, "gamma", "must be in [0, 1]")
        check(self.batch_size >= 1, "batch_size", "must be >= 1")
        check(len(self.hidden) <= 16, "hidden", f"at most 16 layers, got {len(self.hidden)}")
        check_bounds(self, hidden=(1, 8192), actor_lr=(0.0, 1.0), critic_lr=(0.0, 1.0), batch_size=(1, 65536))


def gaussian_exploration(action: torch.Tensor, sigma: float, generator: torch.Generator) -> torch.Tensor:
    """a + sigma * eps, eps ~ N(0, I), clipped to [-1, 1] (DDPG's sigma, TD3's sigma1)."""
    return (action + sigma * torch.randn(action.shape, generator=generator).to(action.device)).clamp(-1.0, 1.0)


def adam(params, lr: float) -> torch.optim.Adam:
    """Adam with the fused CPU kernel where this torch has it."""
    try:
        return torch.optim.Adam(params, lr=lr, fused=True)
    except (RuntimeError, TypeError):
        return torch.optim.Adam(params, lr=lr, foreach=True)


def optimize(opt: torch.optim.Optimizer, loss: torch.Tensor) -> None:
    """One gradient step of ``opt`` on ``loss``: the only place an agent's optimisers step."""
    opt.zero_grad(set_to_none=True)
    loss.backward()
    opt.step()


@torch.no_grad()
def deterministic_actions(actor: nn.Module, obs: np.ndarray) -> np.ndarray:
    """actor(obs) for a NumPy batch (N, obs_dim): actions (N, act_dim) in [-1, 1]."""
    device = next(actor.parameters()).device
    return actor(torch.as_tensor(obs, dtype=torch.float32, device=device)).cpu().numpy()


def bootstrap_discount(batch: Batch, gamma: float):
    """What multiplies (1 - d) Q_targ(s', .) in every target: gamma, or gamma^k for n-step returns."""
    return gamma if batch.discount is None else batch.discount


class Agent(ABC):
    """An off-policy actor-critic agent acting in the normalised action space [-1, 1]^A.

    Every agent names its losses after the math, ``compute_loss_q(batch)`` and
    ``compute_loss_pi(obs)`` (Spinning Up's names), and ``update(batch)`` steps them with
    :func:`optimize` in the algorithm's order, returning metrics named as Stable-Baselines3
    logs them under ``train/`` (``critic_loss``, ``actor_loss``, ``ent_coef``, ...).
    """

    name: str
    actor: nn.Module  # actor(obs) -> deterministic action in [-1, 1]

    def __init__(self, seed: int, device: str | torch.device = "cpu"):
        # The agent's own generator: exploration noise never touches torch's global RNG. It stays on
        # the CPU, so a seed draws the same noise on every device.
        self.generator = torch.Generator().manual_seed(seed)
        self.device = torch.device(device)
        self.updates = 0

    def act(self, obs: np.ndarray, deterministic: bool = False) -> np.ndarray:
        """Actions (N, A) for observations (N, obs_dim); exploration unless ``deterministic``."""
        if deterministic:
            return deterministic_actions(self.actor, obs)
        with torch.no_grad():
            return self.explore(torch.as_tensor(obs, dtype=torch.float32, device=self.device)).cpu().numpy()

    @staticmethod
    @abstractmethod
    def actor_network(obs_dim: int, act_dim: int, cfg, generator=None) -> nn.Module:
        """The actor alone, as a policy file rebuilds it (no critics, no optimisers)."""

    @abstractmethod
    def explore(self, obs: torch.Tensor) -> torch.Tensor:
        """Exploratory actions in [-1, 1]."""

    @abstractmethod
    def compute_loss_q(self, batch: Batch) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        """The critics' loss on a batch and its detached metrics."""

    @abstractmethod
    def compute_loss_pi(self, obs: torch.Tensor):
        """The actor's loss (the critics frozen, so no gradient reaches them)."""

    @abstractmethod
    def update(self, batch: Batch) -> dict[str, torch.Tensor]:
        """One update on a batch; returns detached scalar metrics."""

    def modules(self) -> dict[str, nn.Module]:
        return {k: v for k, v in vars(self).items() if isinstance(v, nn.Module)}

    def optimizers(self) -> dict[str, torch.optim.Optimizer]:
        return {k: v for k, v in vars(self).items() if isinstance(v, torch.optim.Optimizer)}

    def state_dict(self) -> dict:
        """Everything an exact resume needs: networks, targets, optimisers, RNG, counters."""
        return {
            "modules": {k: m.state_dict() for k, m in self.modules().items()},
            "optimizers": {k: o.state_dict() for k, o in self.optimizers().items()},
            "generator": self.generator.get_state(),
            "updates": self.updates,
            "extra": self.extra_state(),
        }

    def load_state_dict(self, state: dict) -> None:
        for k, m in self.modules().items():
            m.load_state_dict(state["modules"][k])
        for k, o in self.optimizers().items():
            o.load_state_dict(state["optimizers"][k])
        self.generator.set_state(state["generator"])
        self.updates = state["updates"]
        self.load_extra_state(state["extra"])

    def extra_state(self) -> dict:
        return {}

    def load_extra_state(self, state: dict) -> None:  # noqa: B027 - optional hook
        return None


def frozen(module: nn.Module):
    """Context manager: ``module``'s parameters take no gradient inside it."""
    return _Frozen(module)


class _Frozen:
    def __init__(self, module: nn.Module):
        self.params = list(module.parameters())

    def __enter__(self):
        for p in self.params:
            p.requires_grad_(False)

    def __exit__(self, *exc):
        for p in self.params:
            p.requires_grad_(True)
