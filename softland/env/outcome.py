"""How an episode ends: the outcome codes that the env's ``info["outcome"]``, the compiled step
and every record use."""

from __future__ import annotations

import enum


class Outcome(enum.IntEnum):
    """How an episode ended (``info["outcome"]``; RUNNING while it goes on)."""

    RUNNING = 0
    LANDED = 1
    HARD_LANDING = 2
    ATTITUDE_CRASH = 3
    OUT_OF_FUEL = 4
    TIMEOUT = 5


OUTCOME_NAMES = {o: o.name.lower() for o in Outcome if o is not Outcome.RUNNING}
