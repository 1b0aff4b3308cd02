"""What a lander's observation remembers beyond its state, as one layer after the step: the policy's
previous action and the failure flag (the memory columns, :func:`softland.env.observation.fill_memory`),
and the last frames (``observation.history``: the observation now, then the ones before it, newest
first, so that a policy without memory of its own can tell what its dispersions do from how its
lander answers; issue 34, item 4). The step computes one frame; this keeps the rest."""

from __future__ import annotations

import numpy as np

from softland.env.dispersions import Dispersed
from softland.env.observation import fill_memory, frame_dim
from softland.scenario import ScenarioConfig


class ObservationMemory:
    """The memory of ``num_envs`` landers of ``scenario`` that take ``act_dim`` actions."""

    def __init__(self, scenario: ScenarioConfig, num_envs: int, act_dim: int):
        o = self.observation = scenario.observation
        self.scenario = scenario
        self.last_action = np.zeros((num_envs, act_dim))  # observation.previous_action: the policy's last action, clipped; else zeros
        self.frames = np.zeros((num_envs, o.history, frame_dim(scenario)), dtype=np.float32) if o.history > 1 else None  # newest first

    def forget(self, idx) -> None:
        """Landers ``idx`` begin an episode: no previous action."""
        self.last_action[idx] = 0.0

    def fill(self, frame: np.ndarray, dispersed: Dispersed | None, time: np.ndarray, idx=slice(None)) -> np.ndarray:
        """``frame``'s memory columns for landers ``idx``."""
        return fill_memory(frame, self.scenario, self.last_action[idx], dispersed, time, idx)

    def begin(self, mask: np.ndarray, first: np.ndarray) -> np.ndarray:
        """The observations of the landers of ``mask`` from their episode's first frame (repeated: a new
        episode knows nothing before it)."""
        if self.frames is None:
            return first
        self.frames[mask] = first[:, None, :]
        return self.frames[mask].reshape(len(first), -1)

    def after_step(self, frame: np.ndarray, action, dispersed: Dispersed | None, time: np.ndarray) -> np.ndarray:
        """Every lander's observation after a step from its new frame and the ``action`` (valid by now) that led to it."""
        o = self.observation
        if o.previous_action:
            self.last_action = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
        if o.previous_action or o.failure:  # nothing to fill otherwise: keep the step's hot path as it was
            self.fill(frame, dispersed, time)
        if self.frames is None:
            return frame
        self.frames = np.concatenate([frame[:, None, :], self.frames[:, :-1]], axis=1)
        return self.frames.reshape(len(frame), -1).copy()

    def state_dict(self) -> dict:
        return {"last_action": self.last_action.copy(), "history": None if self.frames is None else self.frames.copy()}

    def load_state_dict(self, d: dict) -> None:
        self.last_action = d["last_action"].copy() if d.get("last_action") is not None else np.zeros_like(self.last_action)
        if self.frames is not None:
            self.frames = d["history"].copy()
