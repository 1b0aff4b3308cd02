"""Networks of Fig. 4: MLPs of three 200-unit ReLU layers.

:class:`MLPEnsemble` evaluates ``n`` independent MLPs of the same shape with
batched matrix products, so twin critics (TD3, SAC) and the SAC actor's two
paths (mean and log-std, Fig. 4c) cost one call each. Each member is
initialised like ``torch.nn.Linear`` (uniform in +-1/sqrt(fan_in)).
"""

from __future__ import annotations

import math

import torch
from torch import nn


class MLPEnsemble(nn.Module):
    """``n`` independent MLPs ``sizes[0] -> ... -> sizes[-1]`` with ReLU between layers.

    forward(x): x (B, in) is fed to every member, x (n, B, in) member-wise; returns (n, B, out).
    """

    def __init__(self, n: int, sizes: tuple[int, ...], generator: torch.Generator | None = None):
        super().__init__()
        self.n = n
        self.weights = nn.ParameterList()
        self.biases = nn.ParameterList()
        for fan_in, fan_out in zip(sizes[:-1], sizes[1:]):
            bound = 1.0 / math.sqrt(fan_in)
            w = torch.empty(n, fan_in, fan_out).uniform_(-bound, bound, generator=generator)
            b = torch.empty(n, 1, fan_out).uniform_(-bound, bound, generator=generator)
            self.weights.append(nn.Parameter(w))
            self.biases.append(nn.Parameter(b))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if x.dim() == 2:
            x = x.unsqueeze(0).expand(self.n, -1, -1)
        last = len(self.weights) - 1
        for i, (w, b) in enumerate(zip(self.weights, self.biases)):
            x = torch.baddbmm(b, x, w)
            if i < last:
                x = torch.relu(x)
        return x


class Critics(nn.Module):
    """``n`` Q networks Q_j(s, a) (Fig. 4a): [obs, action] -> 3 x 200 ReLU -> 1. Returns (n, B)."""

    def __init__(self, obs_dim: int, act_dim: int, hidden: tuple[int, ...], n: int, generator=None):
        super().__init__()
        self.net = MLPEnsemble(n, (obs_dim + act_dim, *hidden, 1), generator)

    def forward(self, obs: torch.Tensor, act: torch.Tensor) -> torch.Tensor:
        return self.net(torch.cat([obs, act], dim=-1)).squeeze(-1)


class DeterministicActor(nn.Module):
    """mu(s) (Fig. 4b): obs -> 3 x 200 ReLU -> tanh, in [-1, 1]."""

    def __init__(self, obs_dim: int, act_dim: int, hidden: tuple[int, ...], generator=None):
        super().__init__()
        self.net = MLPEnsemble(1, (obs_dim, *hidden, act_dim), generator)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return torch.tanh(self.net(obs)[0])


LOG_SQRT_2PI = 0.5 * math.log(2.0 * math.pi)


class GaussianActor(nn.Module):
    """SAC policy (Fig. 4c, Eq. 27): a = tanh(mu(s) + sigma(s) * xi), xi ~ N(0, I).

    Two paths of the same structure give mu and log sigma (clamped to
    [log_std_min, log_std_max]); ``shared_trunk`` instead shares the hidden
    layers and splits only the last.
    """

    def __init__(
        self,
        obs_dim: int,
        act_dim: int,
        hidden: tuple[int, ...],
        log_std_min: float,
        log_std_max: float,
        shared_trunk: bool = False,
        generator=None,
    ):
        super().__init__()
        self.log_std_min, self.log_std_max = log_std_min, log_std_max
        if shared_trunk:
            self.trunk = MLPEnsemble(1, (obs_dim, *hidden), generator)
            self.heads = MLPEnsemble(2, (hidden[-1], act_dim), generator)
        else:
            self.trunk = None
            self.heads = MLPEnsemble(2, (obs_dim, *hidden, act_dim), generator)

    def distribution(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        x = obs if self.trunk is None else torch.relu(self.trunk(obs)[0])
        mu, log_std = self.heads(x)
        return mu, log_std.clamp(self.log_std_min, self.log_std_max)

    def sample(self, obs: torch.Tensor, generator: torch.Generator | None = None):
        """Reparameterised sample (Eq. 27) and its log-probability log pi(a|s), tanh-corrected."""
        mu, log_std = self.distribution(obs)
        xi = torch.randn(mu.shape, generator=generator).to(mu.device)
        u = mu + log_std.exp() * xi
        logp_u = (-0.5 * xi.pow(2) - log_std - LOG_SQRT_2PI).sum(-1)
        # log(1 - tanh(u)^2) = 2 (log 2 - u - softplus(-2u)), stable for large |u|
        logp_pi = logp_u - (2.0 * (math.log(2.0) - u - nn.functional.softplus(-2.0 * u))).sum(-1)
        return torch.tanh(u), logp_pi

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        """Deterministic action tanh(mu(s)), used for evaluation."""
        return torch.tanh(self.distribution(obs)[0])


@torch.no_grad()
def polyak_update(target: nn.Module, source: nn.Module, polyak: float) -> None:
    """theta_targ <- polyak * theta_targ + (1 - polyak) * theta (rho in Tables 2-4)."""
    t_params, s_params = list(target.parameters()), list(source.parameters())
    torch._foreach_mul_(t_params, polyak)
    torch._foreach_add_(t_params, s_params, alpha=1.0 - polyak)
