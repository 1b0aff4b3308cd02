"""The observation of Eq. (38) over a batch of landers, its optional blocks after it (position,
fuel, the stopping speed, the plan, and the memory columns: the previous action, the failure flag
and the disturbance estimate), their layout and bounds."""

from __future__ import annotations

import numpy as np

from softland.env.dispersions import Dispersed, thruster_out
from softland.scenario import ScenarioConfig

OBS_DIM = 16  # Eq. (38); scenario.observation can append position, fuel, the stopping speed, the plan and the memory (observation_dim)


ACT_DIM = 6  # the main thrusters' actions (Eq. 39); an RCS adds one (action_dim)


def action_dim(scenario: ScenarioConfig) -> int:
    """Actions a step of ``scenario``'s landers takes: the six thrusters, then the RCS's yaw couple where it has one."""
    return ACT_DIM + int(scenario.lander.rcs.enabled)


# the optional blocks after Eq. (38), in their order, and their widths (``observation.<name>``); the
# previous action is as wide as the action (:func:`action_dim`), the failure flag one column per main thruster
OBSERVATION_BLOCKS = (("position", 3), ("mass", 1), ("stopping_speed", 1), ("plan", 6),
                      ("previous_action", None), ("failure", ACT_DIM), ("disturbance", 3))
MEMORY_BLOCKS = ("previous_action", "failure", "disturbance")  # the last blocks, which the memory layer fills


def _widths(scenario: ScenarioConfig) -> list[tuple[str, int]]:
    """The optional blocks ``scenario``'s observation has, in their order, with their widths."""
    return [(name, action_dim(scenario) if width is None else width) for name, width in OBSERVATION_BLOCKS
            if getattr(scenario.observation, name)]


def observation_blocks(scenario: ScenarioConfig) -> tuple[str, ...]:
    """The optional blocks ``scenario``'s observation has, in their order."""
    return tuple(name for name, _ in _widths(scenario))


def frame_dim(scenario: ScenarioConfig) -> int:
    """Length of one frame of ``scenario``'s observation: Eq. (38) plus the configured extras."""
    return OBS_DIM + sum(width for _, width in _widths(scenario))


def observation_dim(scenario: ScenarioConfig) -> int:
    """Length of the observation vector for ``scenario``: ``observation.history`` frames (:mod:`softland.env.memory`)."""
    return frame_dim(scenario) * scenario.observation.history


def memory_start(scenario: ScenarioConfig) -> int:
    """The first column of the extras the env fills from its own memory (previous action, failure
    flag, disturbance estimate: the last blocks of the table), after those the step computes from the
    state (softland.env.kernel._observation)."""
    memory = sum(width for name, width in _widths(scenario) if name in MEMORY_BLOCKS)
    return frame_dim(scenario) - memory


def observation_bound(scenario: ScenarioConfig) -> np.ndarray:
    """|obs_i| <= bound_i for the layout of :func:`observation_dim`: dv_b, (p, q, r), the position,
    the stopping speed and the plan's terms are unbounded; sines, cosines, the quaternion, the fuel fraction, the
    previous action and the failure flag lie in [-1, 1], the disturbance estimate is unbounded; each
    frame of the history alike."""
    o = scenario.observation
    bound = np.full(frame_dim(scenario), np.inf, dtype=np.float32)
    bound[3:9] = bound[12:OBS_DIM] = 1.0
    if o.mass:
        bound[OBS_DIM + 3 * o.position] = 1.0
    bound[memory_start(scenario):] = 1.0
    if o.disturbance:
        bound[-3:] = np.inf
    return np.tile(bound, o.history)


def fill_memory(obs: np.ndarray, scenario: ScenarioConfig, last_action: np.ndarray, dispersed: Dispersed | None,
                time: np.ndarray, idx=slice(None), disturbance: np.ndarray | None = None) -> np.ndarray:
    """Fill ``obs``'s last columns for landers ``idx`` from what the env remembers rather than the
    state: the policy's previous action (``last_action``, theirs), and which thruster is out
    (dispersions' engine_out). The flag is exact, like the baseline's knowledge: ``off``, before the
    first period that starts at or after the failure time (the first without thrust); ``stuck``, one
    period later, once the thrust it holds is set, so that a policy cannot choose it. Then the
    disturbance estimate (``disturbance``, theirs: :mod:`softland.env.disturbance`)."""
    o, col = scenario.observation, memory_start(scenario)
    if o.previous_action:
        obs[:, col : col + last_action.shape[1]] = last_action  # the six thrusters' and, with an RCS, its couple's
        col += last_action.shape[1]
    if o.failure:
        obs[:, col : col + ACT_DIM] = 0.0
        if dispersed is not None:
            late = scenario.sim.dt if scenario.dispersions.engine_out.mode == "stuck" else 0.0
            rows = np.flatnonzero(thruster_out(dispersed, time - late)[idx])
            obs[rows, col + dispersed.failed[idx][rows]] = 1.0
        col += ACT_DIM
    if o.disturbance:
        obs[:, col : col + 3] = disturbance[:, :3]
    return obs
