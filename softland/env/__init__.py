"""The paper's MDP (Section 3): batched environment, reference velocity, reward, wind."""

from softland.env.observation import OBS_DIM
from softland.env.outcome import OUTCOME_NAMES, Outcome
from softland.env.vector import ACT_DIM, VectorLanderEnv

__all__ = ["ACT_DIM", "OBS_DIM", "OUTCOME_NAMES", "Outcome", "VectorLanderEnv"]
