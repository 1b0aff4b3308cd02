"""What is true of each lander, which its observation may not say: handed out by the env, never read from it.

:class:`~softland.env.vector.VectorLanderEnv` puts a :class:`Truth` in the info of every ``reset``
and ``step`` (``info["truth"]``). Privileged controllers (a GNC stack reading its navigation
filter, told of a failed thruster) take ``(observation, truth)``; evaluation records outcomes from
it. A learned policy sees the observation alone.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from softland.env.dispersions import Dispersed, thruster_out


class Truth(NamedTuple):
    """Each lander now, for the observation the same call returned (after a same-step autoreset, the
    new episode's). The arrays are the env's: its next ``reset`` or ``step`` may overwrite them, so
    copy what you keep."""

    state: np.ndarray  # (N, 14): position, velocity, quaternion, rates, mass (softland.sim.dynamics' layout)
    time: np.ndarray  # (N,) s since the lander's episode began
    episode_start: np.ndarray  # (N,) bool: the observation is its episode's first
    thruster_out: np.ndarray  # (N,) bool: its failed thruster is out in the control period that starts now
    dispersed: Dispersed | None  # each lander's drawn parameters and failure (which thruster, when); None without dispersions


def truth_now(state: np.ndarray, time: np.ndarray, episode_start: np.ndarray, dispersed: Dispersed | None) -> Truth:
    """The :class:`Truth` of landers in ``state`` at ``time`` (``episode_start``: which begin an episode now)."""
    out = thruster_out(dispersed, time) if dispersed is not None else np.zeros(len(time), dtype=bool)
    return Truth(state, time, episode_start, out, dispersed)
