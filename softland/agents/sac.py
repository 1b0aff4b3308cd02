"""SAC (Section 2.2 (3), Eqs. 25-29).

Critics: y = r + gamma (1 - d) (min_j Q_targ,j(s', a') - alpha log pi(a'|s')), a' ~ pi(.|s')  (Eq. 25)
Actor:   minimise E[alpha log pi(a~|s) - min_j Q_j(s, a~)], a~ = tanh(mu + sigma xi)         (Eqs. 27-29)
Temperature: fixed alpha (Table 4), or tuned towards entropy -|A| when ``autotune``.
Targets: Polyak averaging with rho every update. Defaults are Table 4.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass

import torch

from softland.agents.base import Agent, Batch, OffPolicyConfig, adam, bootstrap_discount, frozen, optimize
from softland.agents.networks import Critics, GaussianActor, polyak_update
from softland.config import check, check_bounds


@dataclass(frozen=True)
class SACConfig(OffPolicyConfig):
    # Table 4: actor_lr = critic_lr = 1e-3 and rho = 0.995 are the shared defaults
    alpha: float = 0.05  # Table 4 (initial value when autotune)
    autotune: bool = False  # the paper keeps alpha fixed
    target_entropy: float | None = None  # None: -|A|
    alpha_lr: float = 3e-4
    log_std_min: float = -20.0
    log_std_max: float = 2.0

    def __post_init__(self):
        super().__post_init__()
        check(self.alpha > 0, "alpha", "must be > 0")
        check(self.alpha_lr > 0, "alpha_lr", "must be > 0")
        check(self.log_std_min < self.log_std_max, "log_std_min", "must be < log_std_max")
        check_bounds(self, alpha=(0.0, 1e3), alpha_lr=(0.0, 1.0), log_std_min=(-50.0, 10.0), log_std_max=(-50.0, 10.0),
                     target_entropy=(-1e3, 1e3))


class SAC(Agent):
    name = "sac"

    @staticmethod
    def actor_network(obs_dim: int, act_dim: int, cfg: SACConfig, generator=None) -> GaussianActor:
        return GaussianActor(obs_dim, act_dim, cfg.hidden, cfg.log_std_min, cfg.log_std_max, generator=generator)

    def __init__(self, obs_dim: int, act_dim: int, cfg: SACConfig, seed: int = 0, device: str | torch.device = "cpu"):
        super().__init__(seed, device)
        self.cfg = cfg
        init = torch.Generator().manual_seed(seed + 1)  # on the CPU: every device starts alike
        self.actor = self.actor_network(obs_dim, act_dim, cfg, init).to(self.device)
        self.critic = Critics(obs_dim, act_dim, cfg.hidden, n=2, generator=init).to(self.device)  # Q1, Q2
        self.critic_targ = copy.deepcopy(self.critic).requires_grad_(False)
        self.actor_opt = adam(self.actor.parameters(), cfg.actor_lr)
        self.critic_opt = adam(self.critic.parameters(), cfg.critic_lr)
        self.log_alpha = torch.tensor(float(cfg.alpha), device=self.device).log()
        self.target_entropy = -float(act_dim) if cfg.target_entropy is None else cfg.target_entropy
        if cfg.autotune:
            self.log_alpha.requires_grad_(True)
            self.alpha_opt = adam([self.log_alpha], cfg.alpha_lr)

    @property
    def alpha(self) -> float:
        return float(self.log_alpha.detach().exp())

    def explore(self, obs: torch.Tensor) -> torch.Tensor:
        return self.actor.sample(obs, self.generator)[0]

    @torch.no_grad()
    def target(self, batch: Batch, next_act: torch.Tensor, next_logp: torch.Tensor) -> torch.Tensor:
        """y of Eq. (25) for a given a' ~ pi(.|s') and log pi(a'|s')."""
        q1_targ, q2_targ = self.critic_targ(batch.next_obs, next_act)
        alpha = self.log_alpha.detach().exp()
        return batch.rew + bootstrap_discount(batch, self.cfg.gamma) * (1.0 - batch.done) * (torch.min(q1_targ, q2_targ) - alpha * next_logp)

    def compute_loss_q(self, batch: Batch) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        with torch.no_grad():
            next_act, next_logp = self.actor.sample(batch.next_obs, self.generator)
        y = self.target(batch, next_act, next_logp)
        q1, q2 = self.critic(batch.obs, batch.act)
        loss_q = (q1 - y).pow(2).mean() + (q2 - y).pow(2).mean()
        return loss_q, {"critic_loss": loss_q.detach(), "q_mean": q1.detach().mean()}

    def compute_loss_pi(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Eq. (29) as a loss, and log pi(a~|s); the critics are frozen so no gradient reaches them."""
        act, logp_pi = self.actor.sample(obs, self.generator)
        with frozen(self.critic):
            q1_pi, q2_pi = self.critic(obs, act)
        alpha = self.log_alpha.detach().exp()
        return (alpha * logp_pi - torch.min(q1_pi, q2_pi)).mean(), logp_pi

    def compute_loss_alpha(self, logp_pi: torch.Tensor) -> torch.Tensor:
        """The temperature's loss: alpha rises while the entropy is below its target."""
        return -(self.log_alpha * (logp_pi.detach() + self.target_entropy)).mean()

    def update(self, batch: Batch) -> dict[str, torch.Tensor]:
        loss_q, metrics = self.compute_loss_q(batch)
        optimize(self.critic_opt, loss_q)
        loss_pi, logp_pi = self.compute_loss_pi(batch.obs)
        optimize(self.actor_opt, loss_pi)
        metrics.update(actor_loss=loss_pi.detach(), entropy=-logp_pi.detach().mean())
        if self.cfg.autotune:
            loss_alpha = self.compute_loss_alpha(logp_pi)
            optimize(self.alpha_opt, loss_alpha)
            metrics["ent_coef_loss"] = loss_alpha.detach()
        metrics["ent_coef"] = self.log_alpha.detach().exp()
        polyak_update(self.critic_targ, self.critic, self.cfg.polyak)
        self.updates += 1
        return metrics

    def extra_state(self) -> dict:
        return {"log_alpha": self.log_alpha.detach().clone()}

    def load_extra_state(self, state: dict) -> None:
        with torch.no_grad():
            self.log_alpha.copy_(state["log_alpha"])
