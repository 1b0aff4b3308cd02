"""Reference velocity field, Eq. (31)."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from softland.scenario import ReferenceConfig


def reference_velocity(r: np.ndarray, cfg: ReferenceConfig) -> np.ndarray:
    """v_ref (N, 3) at positions r (N, 3).

    ``guidance``: v_ref = -(r - r1)/k_v1 for h >= h1, -(r - r2)/k_v2 below (Eq. 31).
    Aim points below ground (r1_z, r2_z < 0) make the field reach h = 0 in finite time.
    ``constant``: v_ref = cfg.velocity everywhere (the velocity-tracking test of Fig. 6).
    """
    if cfg.mode == "constant":
        return np.broadcast_to(np.asarray(cfg.velocity, dtype=float), r.shape).copy()
    high = (r[:, 2] >= cfg.h1)[:, None]
    upper = (np.asarray(cfg.r1) - r) / cfg.k_v1
    lower = (np.asarray(cfg.r2) - r) / cfg.k_v2
    return np.where(high, upper, lower)


class PlanReference(NamedTuple):
    """Each lander's fuel-optimal plan (``reference.mode: optimal``), nodes uniform in time."""

    final_time: np.ndarray  # (N,) s
    position: np.ndarray  # (N, K, 3)
    velocity: np.ndarray  # (N, K, 3)
    acceleration: np.ndarray  # (N, K, 3) thrust acceleration
