"""Reward of Eqs. (30)-(36), term by term."""

from __future__ import annotations

import numpy as np

from softland.scenario import RewardConfig

REWARD_TERMS = ("goal", "velocity", "crash", "fuel", "constant", "position", "landing_error")


def reward_terms(
    velocity_error: np.ndarray,
    mass_rate: np.ndarray,
    landed: np.ndarray,
    crashed: np.ndarray,
    cfg: RewardConfig,
    position_error: np.ndarray | float = 0.0,
    touchdown_distance: np.ndarray | float = 0.0,
) -> dict[str, np.ndarray]:
    """Each term of Eq. (36) per lander, and the precision task's two.

    velocity_error: |v - v_ref| (Eq. 32); mass_rate: sum(T_i)/(I_sp g0), kg/s (Eq. 34 with g0);
    landed: soft landing (Eq. 30); crashed: attitude crash (Eq. 33), hard landing or no fuel;
    position_error: |r - r_ref| (optimal reference); touchdown_distance: horizontal distance from
    the target of a lander that touched down in this step, else 0.
    """
    return {
        "goal": cfg.goal * landed,
        "velocity": cfg.velocity * velocity_error,
        "crash": cfg.crash * crashed,
        "fuel": cfg.fuel * mass_rate,
        "constant": np.full(velocity_error.shape, cfg.constant),
        "position": cfg.position * position_error * np.ones(velocity_error.shape),
        "landing_error": cfg.landing_error * touchdown_distance * np.ones(velocity_error.shape),
    }
