"""How an episode ends: the outcome codes that the env's ``info["outcome"]``, the step and every
record use, and the :class:`Ending` that the step (:func:`softland.env.kernel._ending`: Eqs. (30)
and (33)) and the time limit's layer (:mod:`softland.env.time_limit`) fill."""

from __future__ import annotations

import enum
import math
from typing import NamedTuple

import numpy as np

from softland.scenario import ScenarioConfig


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
    """Control periods in an episode that runs to T_f: the first k with k dt >= T_f (:mod:`softland.env.time_limit`)."""
    return math.ceil((scenario.sim.t_final - 1e-9) / scenario.sim.dt - 1e-9)


class Ending(NamedTuple):
    """How each lander's step ended: Eq. (30)'s soft landing, Eq. (33)'s crash and the rest."""

    outcome: np.ndarray  # (N,) int8 Outcome codes; RUNNING where the episode goes on
    landed: np.ndarray  # (N,) bool, Eq. (30): earns lambda
    failed: np.ndarray  # (N,) bool, terminated but not landed: charged eta
    terminated: np.ndarray
    truncated: np.ndarray
    speed: np.ndarray  # (N,) |v|, m/s
