"""How an episode ends: Eqs. (30) and (33) on the states after a step, the time limit, and the
outcome codes that the env's ``info["outcome"]``, the compiled step and every record use."""

from __future__ import annotations

import enum
import math
from typing import NamedTuple

import numpy as np

from softland.scenario import ScenarioConfig
from softland.sim.dynamics import POS, RATE, VEL


class Outcome(enum.IntEnum):
    """How an episode ended (``info["outcome"]``; RUNNING while it goes on)."""

    RUNNING = 0
    LANDED = 1
    HARD_LANDING = 2
    ATTITUDE_CRASH = 3
    OUT_OF_FUEL = 4
    TIMEOUT = 5


OUTCOME_NAMES = {o: o.name.lower() for o in Outcome if o is not Outcome.RUNNING}


def episode_steps(scenario: ScenarioConfig) -> int:
    """Control periods in an episode that runs to T_f: the first k with k dt >= T_f (see :func:`classify`)."""
    return math.ceil((scenario.sim.t_final - 1e-9) / scenario.sim.dt - 1e-9)


class Ending(NamedTuple):
    """How each lander's step ended: Eq. (30)'s soft landing, Eq. (33)'s crash and the rest."""

    outcome: np.ndarray  # (N,) int8 Outcome codes; RUNNING where the episode goes on
    landed: np.ndarray  # (N,) bool, Eq. (30): earns lambda
    failed: np.ndarray  # (N,) bool, terminated but not landed: charged eta
    terminated: np.ndarray
    truncated: np.ndarray
    speed: np.ndarray  # (N,) |v|, m/s


def classify(s: np.ndarray, cos_euler: np.ndarray, exhausted: np.ndarray, t: np.ndarray, scenario: ScenarioConfig) -> Ending:
    """Eqs. (30) and (33) on the states after a step; ``exhausted``: the fuel ran out in it."""
    lim = scenario.limits
    touchdown = s[:, POS][:, 2] < 0.0
    speed = np.sqrt(np.einsum("ni,ni->n", s[:, VEL], s[:, VEL]))
    cos_tilt = np.minimum(cos_euler[:, 0], cos_euler[:, 1])  # cos of the larger of |phi|, |theta|
    soft = (
        touchdown
        & (s[:, VEL][:, 2] < 0.0)
        & (speed < lim.touchdown_speed)
        & (cos_tilt > np.cos(np.deg2rad(lim.touchdown_attitude_deg)))
        & (np.sqrt(np.einsum("ni,ni->n", s[:, RATE], s[:, RATE])) < lim.touchdown_rate)
    )
    if lim.touchdown_yaw_deg is not None:
        soft &= cos_euler[:, 2] > np.cos(np.deg2rad(lim.touchdown_yaw_deg))
    attitude_crash = ~touchdown & (cos_tilt < np.cos(np.deg2rad(lim.crash_attitude_deg)))
    out_of_fuel = ~touchdown & ~attitude_crash & exhausted
    terminated = touchdown | attitude_crash | out_of_fuel
    timed_out = ~terminated & (t >= scenario.sim.t_final - 1e-9)
    if scenario.sim.timeout == "fail":
        terminated, truncated = terminated | timed_out, np.zeros_like(timed_out)
    else:
        truncated = timed_out
    outcome = np.zeros(s.shape[0], dtype=np.int8)
    outcome[soft] = Outcome.LANDED
    outcome[touchdown & ~soft] = Outcome.HARD_LANDING
    outcome[attitude_crash] = Outcome.ATTITUDE_CRASH
    outcome[out_of_fuel] = Outcome.OUT_OF_FUEL
    outcome[timed_out] = Outcome.TIMEOUT
    return Ending(outcome, soft, terminated & ~soft, terminated, truncated, speed)
