"""The controllers that read the truth as well as the observation, and how any policy is asked for an action."""

from __future__ import annotations

import numpy as np

from softland.env.truth import Truth


class Privileged:
    """A controller that reads each lander's :class:`~softland.env.truth.Truth`, as a GNC stack reads
    its navigation filter and is told of a failed thruster: ``controller(obs, truth) -> action (N, 6)``.
    A learned policy is not one: it is asked ``policy(obs)``."""

    def __call__(self, obs: np.ndarray, truth: Truth) -> np.ndarray:
        raise NotImplementedError


def act(policy, obs: np.ndarray, truth: Truth) -> np.ndarray:
    """``policy``'s action: a :class:`Privileged` controller is handed the truth, any other policy sees ``obs`` alone."""
    return policy(obs, truth) if isinstance(policy, Privileged) else policy(obs)
