"""DDPG (Section 2.2 (1), Algorithm 1, Eqs. 12-15).

Critic: minimise (Q(s, a) - y)^2 with y = r + gamma (1 - d) Q_targ(s', mu_targ(s'))   (Eqs. 14-15)
Actor:  maximise Q(s, mu(s))
Targets: theta_targ <- rho theta_targ + (1 - rho) theta; exploration a = clip(mu(s) + sigma eps, -1, 1).
Defaults are Table 2.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch

from softland.agents.base import Batch, OffPolicyConfig, bootstrap_discount, optimize
from softland.agents.deterministic import DeterministicAgent
from softland.agents.networks import polyak_update
from softland.config import check, check_bounds


@dataclass(frozen=True)
class DDPGConfig(OffPolicyConfig):
    critic_lr: float = 5e-4  # Table 2 (actor_lr 1e-3 is the shared default)
    polyak: float = 0.998  # rho, Table 2
    exploration_noise: float = 0.02  # sigma, Table 2

    def __post_init__(self):
        super().__post_init__()
        check(self.exploration_noise >= 0, "exploration_noise", "must be >= 0")
        check_bounds(self, exploration_noise=(0.0, 10.0))


class DDPG(DeterministicAgent):
    name = "ddpg"
    n_critics = 1
    cfg: DDPGConfig

    @torch.no_grad()
    def target(self, batch: Batch) -> torch.Tensor:
        """y of Eqs. (14)-(15)."""
        q_targ = self.critic_targ(batch.next_obs, self.actor_targ(batch.next_obs))[0]
        return batch.rew + bootstrap_discount(batch, self.cfg.gamma) * (1.0 - batch.done) * q_targ

    def compute_loss_q(self, batch: Batch) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        q = self.critic(batch.obs, batch.act)[0]
        loss_q = (q - self.target(batch)).pow(2).mean()
        return loss_q, {"critic_loss": loss_q.detach(), "q_mean": q.detach().mean()}

    def update(self, batch: Batch) -> dict[str, torch.Tensor]:
        loss_q, metrics = self.compute_loss_q(batch)
        optimize(self.critic_opt, loss_q)
        loss_pi = self.compute_loss_pi(batch.obs)
        optimize(self.actor_opt, loss_pi)
        polyak_update(self.actor_targ, self.actor, self.cfg.polyak)
        polyak_update(self.critic_targ, self.critic, self.cfg.polyak)
        self.updates += 1
        return {**metrics, "actor_loss": loss_pi.detach()}
