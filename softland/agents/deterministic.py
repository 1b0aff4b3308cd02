"""What DDPG and TD3 share: a deterministic actor mu(s) (Fig. 4b) explored with Gaussian
noise, ``n_critics`` critics (Fig. 4a), a target copy of each, and the actor step
"maximise Q_1(s, mu(s))" of Algorithm 1 (TD3 uses Q_1 too)."""

from __future__ import annotations

import copy

import torch

from softland.agents.base import Agent, OffPolicyConfig, adam, frozen, gaussian_exploration
from softland.agents.networks import Critics, DeterministicActor


class DeterministicAgent(Agent):
    n_critics: int

    @staticmethod
    def actor_network(obs_dim: int, act_dim: int, cfg: OffPolicyConfig, generator=None) -> DeterministicActor:
        return DeterministicActor(obs_dim, act_dim, cfg.hidden, generator)

    def __init__(self, obs_dim: int, act_dim: int, cfg: OffPolicyConfig, seed: int = 0, device: str | torch.device = "cpu"):
        super().__init__(seed, device)
        self.cfg = cfg
        init = torch.Generator().manual_seed(seed + 1)  # actor first, then the critics; on the CPU, so every device starts alike
        self.actor = self.actor_network(obs_dim, act_dim, cfg, init).to(self.device)
        self.critic = Critics(obs_dim, act_dim, cfg.hidden, n=self.n_critics, generator=init).to(self.device)
        self.actor_targ = copy.deepcopy(self.actor).requires_grad_(False)
        self.critic_targ = copy.deepcopy(self.critic).requires_grad_(False)
        self.actor_opt = adam(self.actor.parameters(), cfg.actor_lr)
        self.critic_opt = adam(self.critic.parameters(), cfg.critic_lr)

    def explore(self, obs: torch.Tensor) -> torch.Tensor:
        return gaussian_exploration(self.actor(obs), self.cfg.exploration_noise, self.generator)

    def compute_loss_pi(self, obs: torch.Tensor) -> torch.Tensor:
        """-Q_1(s, mu(s)); the critics are frozen so no gradient reaches them."""
        with frozen(self.critic):
            return -self.critic(obs, self.actor(obs))[0].mean()
