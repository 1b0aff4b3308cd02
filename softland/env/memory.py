"""What a lander's observation remembers beyond its state, as one layer after the step: the policy's
previous action, the failure flag and the disturbance estimate (the memory columns, :func:`softland.env.observation.fill_memory`),
and the last frames (``observation.history``: the observation now, then the ones before it, newest
first, so that a policy without memory of its own can tell what its dispersions do from how its
lander answers; issue 34, item 4). The step computes one frame; this layer fills its memory columns
and moves the frames on, which the env's :class:`~softland.env.state.LanderState` holds."""

from __future__ import annotations

import numpy as np

from softland.env.disturbance import DisturbanceEstimate
from softland.env.observation import OBS_DIM, fill_memory, frame_dim
from softland.env.state import LanderState
from softland.scenario import ScenarioConfig


class ObservationMemory:
    """The memory layer of ``scenario``'s landers that take ``act_dim`` actions. What it remembers is
    in the env's :class:`~softland.env.state.LanderState` (``last_action``, ``frames``, ``disturbance``);
    this holds only how to fill and move it on."""

    def __init__(self, scenario: ScenarioConfig, act_dim: int, params):
        self.scenario, self.observation, self.act_dim = scenario, scenario.observation, act_dim
        o = self.observation
        self.disturbance = DisturbanceEstimate(scenario, params, OBS_DIM + 3 * o.position if o.mass else None) if o.disturbance else None

    def empty(self, num_envs: int) -> dict:
        """What landers that remember nothing hold, as :class:`~softland.env.state.LanderState`'s fields:
        ``last_action``, the policy's last action, clipped (zeros; kept for ``observation.previous_action``
        and ``disturbance``); ``frames``, ``observation.history``'s, newest first; ``disturbance``, the estimate's state."""
        o = self.observation
        frames = np.zeros((num_envs, o.history, frame_dim(self.scenario)), dtype=np.float32) if o.history > 1 else None
        return {"last_action": np.zeros((num_envs, self.act_dim)), "frames": frames,
                "disturbance": None if self.disturbance is None else self.disturbance.empty(num_envs)}

    @staticmethod
    def forget(state: LanderState, idx) -> None:
        """Landers ``idx`` begin an episode: no previous action, no disturbance estimate (the reset layer, in the env's state)."""
        state.last_action[idx] = 0.0
        if state.disturbance is not None:
            state.disturbance[idx, :3] = 0.0  # (begin sets the rates, from the first frame)

    def fill(self, frame: np.ndarray, state: LanderState, idx=slice(None)) -> np.ndarray:
        """``frame``'s memory columns for landers ``idx`` of ``state``."""
        return fill_memory(frame, self.scenario, state.last_action[idx], state.dispersed, state.time, idx,
                           None if state.disturbance is None else state.disturbance[idx])

    @staticmethod
    def begin(state: LanderState, mask: np.ndarray, first: np.ndarray) -> np.ndarray:
        """The observations of the landers of ``mask`` from their episode's first frame (repeated: a new
        episode knows nothing before it; the reset layer, in the env's state)."""
        if state.disturbance is not None:
            DisturbanceEstimate.begin(state.disturbance, mask, first)
        if state.frames is None:
            return first
        state.frames[mask] = first[:, None, :]
        return state.frames[mask].reshape(len(first), -1)

    def after_step(self, state: LanderState, frame: np.ndarray, action) -> tuple[LanderState, np.ndarray]:
        """(the state remembering the step, every lander's observation) after a step to ``state`` with
        its new ``frame`` from the ``action`` (valid by now) that led to it. ``state`` is not changed;
        ``frame``'s memory columns are filled in place (without a history it is the observation)."""
        o = self.observation
        if o.previous_action or o.disturbance:
            last = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
            state = (state._replace(last_action=last) if self.disturbance is None else
                     state._replace(last_action=last, disturbance=self.disturbance.update(state.disturbance, frame, last)))
        if o.previous_action or o.failure or o.disturbance:  # nothing to fill otherwise: keep the step's hot path as it was
            self.fill(frame, state)
        if state.frames is None:
            return state, frame
        state = state._replace(frames=np.concatenate([frame[:, None, :], state.frames[:, :-1]], axis=1))
        return state, state.frames.reshape(len(frame), -1).copy()
