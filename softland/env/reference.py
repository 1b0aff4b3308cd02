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


def plan_reference(plan: PlanReference, t: np.ndarray, touchdown_speed: float, gravity: float):
    """(r_ref, v_ref, u_ref), each (N, 3), of every lander's plan at its time t (linear between
    nodes). Past its end a plan goes on straight down at the touchdown speed, thrust balancing gravity."""
    n, k = plan.position.shape[0], plan.position.shape[1] - 1
    step = np.maximum(plan.final_time, 1e-9) / k
    x = np.clip(t / step, 0.0, k)
    i = np.minimum(x.astype(np.int64), k - 1)
    f = (x - i)[:, None]
    rows = np.arange(n)
    out = [a[rows, i] * (1 - f) + a[rows, i + 1] * f for a in (plan.position, plan.velocity, plan.acceleration)]
    past = (t > plan.final_time) | (plan.final_time <= 0)  # a lander without a feasible plan descends at once
    if past.any():
        out[0][past] = np.stack([np.zeros(past.sum()), np.zeros(past.sum()), -touchdown_speed * (t[past] - plan.final_time[past])], 1)
        out[1][past] = (0.0, 0.0, -touchdown_speed)
        out[2][past] = (0.0, 0.0, gravity)
    return tuple(out)
