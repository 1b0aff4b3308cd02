"""The reward terms of Eqs. (30)-(36) by name, in the order the step computes them
(:func:`softland.env.kernel._reward`) and ``info["reward_terms"]`` holds them."""

from __future__ import annotations

REWARD_TERMS = ("goal", "velocity", "crash", "fuel", "constant", "position", "landing_error")
