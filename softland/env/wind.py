"""Wind disturbance (Section 2.1): a horizontal force, steady part plus sinusoidal gusts.

The parameters are drawn once per episode from the lander's own generator, so
stepping needs no random draws: F(t) = F0 + sum_k A_k sin(w_k t + phase_k).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from softland.scenario import WindConfig


class WindParams(NamedTuple):
    steady: np.ndarray  # (N, 2) N
    amplitude: np.ndarray  # (N, K, 2) N
    omega: np.ndarray  # (N, K) rad/s
    phase: np.ndarray  # (N, K, 2) rad


def wind_uniforms(cfg: WindConfig) -> int:
    """Number of U(0, 1) draws one lander's wind needs."""
    return 2 + 5 * cfg.gust_components


def wind_from_uniforms(u: np.ndarray, cfg: WindConfig) -> WindParams:
    """Map uniforms (N, wind_uniforms(cfg)) to per-lander wind parameters."""
    n, k = u.shape[0], cfg.gust_components
    scale = 1.0 if cfg.enabled else 0.0
    steady = scale * cfg.steady_force * (2.0 * u[:, 0:2] - 1.0)
    amplitude = scale * cfg.gust_amplitude * u[:, 2 : 2 + 2 * k].reshape(n, k, 2)
    lo, hi = cfg.gust_period
    period = lo + (hi - lo) * u[:, 2 + 2 * k : 2 + 3 * k]
    phase = 2.0 * np.pi * u[:, 2 + 3 * k : 2 + 5 * k].reshape(n, k, 2)
    return WindParams(steady, amplitude, 2.0 * np.pi / period, phase)
