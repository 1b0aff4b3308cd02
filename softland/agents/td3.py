"""TD3 (Section 2.2 (2), Eqs. 16-17): DDPG plus three tricks.

Clipped double-Q:   y = r + gamma (1 - d) min_j Q_targ,j(s', a~')                     (Eq. 16)
Policy smoothing:   a~' = clip(mu_targ(s') + clip(eps, -c, c), -1, 1), eps ~ N(0, sigma2) (Eq. 17)
Delayed updates:    actor and all targets every ``policy_delay`` critic updates.
Defaults are Table 3 (sigma1 = exploration, sigma2 = policy_noise, c = noise_clip).
"""

from __future__ import annotations

from dataclasses import dataclass

import torch

from softland.agents.base import Batch, OffPolicyConfig, bootstrap_discount, optimize
from softland.agents.deterministic import DeterministicAgent
from softland.agents.networks import polyak_update
from softland.config import check, check_bounds


@dataclass(frozen=True)
class TD3Config(OffPolicyConfig):
    # Table 3: actor_lr = critic_lr = 1e-3 and rho = 0.995 are the shared defaults
    exploration_noise: float = 0.02  # sigma1, Table 3
    policy_noise: float = 0.02  # sigma2, Table 3
    noise_clip: float = 0.02  # c, Table 3
    policy_delay: int = 2  # the TD3 authors' value; unstated in the paper

    def __post_init__(self):
        super().__post_init__()
        check(self.exploration_noise >= 0, "exploration_noise", "must be >= 0")
        check(self.policy_noise >= 0, "policy_noise", "must be >= 0")
        check(self.noise_clip >= 0, "noise_clip", "must be >= 0")
        check(self.policy_delay >= 1, "policy_delay", "must be >= 1")
        check_bounds(self, exploration_noise=(0.0, 10.0), policy_noise=(0.0, 10.0), noise_clip=(0.0, 10.0), policy_delay=(1, 1000))


class TD3(DeterministicAgent):
    name = "td3"
    n_critics = 2  # Q1, Q2
    cfg: TD3Config

    @torch.no_grad()
    def target_action(self, next_obs: torch.Tensor) -> torch.Tensor:
        """a~' of Eq. (17)."""
        a = self.actor_targ(next_obs)
        eps = self.cfg.policy_noise * torch.randn(a.shape, generator=self.generator).to(a.device)
        c = self.cfg.noise_clip
        return (a + eps.clamp(-c, c)).clamp(-1.0, 1.0)

    @torch.no_grad()
    def target(self, batch: Batch, next_act: torch.Tensor) -> torch.Tensor:
        """y of Eq. (16)."""
        q1_targ, q2_targ = self.critic_targ(batch.next_obs, next_act)
        return batch.rew + bootstrap_discount(batch, self.cfg.gamma) * (1.0 - batch.done) * torch.min(q1_targ, q2_targ)

    def compute_loss_q(self, batch: Batch) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        y = self.target(batch, self.target_action(batch.next_obs))
        q1, q2 = self.critic(batch.obs, batch.act)
        loss_q = (q1 - y).pow(2).mean() + (q2 - y).pow(2).mean()
        return loss_q, {"critic_loss": loss_q.detach(), "q_mean": q1.detach().mean()}

    def update(self, batch: Batch) -> dict[str, torch.Tensor]:
        loss_q, metrics = self.compute_loss_q(batch)
        optimize(self.critic_opt, loss_q)
        self.updates += 1
        if self.updates % self.cfg.policy_delay == 0:
            loss_pi = self.compute_loss_pi(batch.obs)
            optimize(self.actor_opt, loss_pi)
            metrics["actor_loss"] = loss_pi.detach()
            polyak_update(self.actor_targ, self.actor, self.cfg.polyak)
            polyak_update(self.critic_targ, self.critic, self.cfg.polyak)
        return metrics
