"""The observation of Eq. (38) over a batch of landers, its optional blocks after it (position,
fuel, the plan, and the memory columns: the previous action and the failure flag), their layout
and bounds."""

from __future__ import annotations

import numpy as np

from softland.env.dispersions import Dispersed, thruster_out
from softland.env.reference import reference_velocity
from softland.scenario import ScenarioConfig
from softland.sim.dynamics import MASS, POS, QUAT, RATE, VEL
from softland.sim.rotation import euler_trig_from_dcm

OBS_DIM = 16  # Eq. (38); scenario.observation can append position, fuel, the plan and the memory (observation_dim)


ACT_DIM = 6  # the main thrusters' actions (Eq. 39); an RCS adds one (action_dim)


def action_dim(scenario: ScenarioConfig) -> int:
    """Actions a step of ``scenario``'s landers takes: the six thrusters, then the RCS's yaw couple where it has one."""
    return ACT_DIM + int(scenario.lander.rcs.enabled)


# the optional blocks after Eq. (38), in their order, and their widths (``observation.<name>``); the
# previous action is as wide as the action (:func:`action_dim`), the failure flag one column per main thruster
OBSERVATION_BLOCKS = (("position", 3), ("mass", 1), ("plan", 6), ("previous_action", None), ("failure", ACT_DIM))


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
    flag: the last blocks of the table), after those :func:`observe` computes from the state."""
    memory = sum(width for name, width in _widths(scenario) if name in ("previous_action", "failure"))
    return frame_dim(scenario) - memory


def observation_bound(scenario: ScenarioConfig) -> np.ndarray:
    """|obs_i| <= bound_i for the layout of :func:`observation_dim`: dv_b, (p, q, r), the position
    and the plan's terms are unbounded; sines, cosines, the quaternion, the fuel fraction, the
    previous action and the failure flag lie in [-1, 1]; each frame of the history alike."""
    o = scenario.observation
    bound = np.full(frame_dim(scenario), np.inf, dtype=np.float32)
    bound[3:9] = bound[12:OBS_DIM] = 1.0
    if o.mass:
        bound[OBS_DIM + 3 * o.position] = 1.0
    bound[memory_start(scenario):] = 1.0
    return np.tile(bound, o.history)


def observe(s: np.ndarray, c_eb: np.ndarray, scenario: ScenarioConfig, ref=None, dry_mass=None):
    """Eq. (38) for states ``s`` (N, 14) with C_e^b ``c_eb``, and what the rest of the step
    reuses: (obs (N, frame_dim) float32, one frame, cos of the Euler angles (N, 3), v - v_ref (N, 3)).
    The memory columns (``observation.previous_action``, ``observation.failure``) come back as
    zeros: :func:`fill_memory` fills them.
    ``ref``: (r_ref, v_ref, u_ref) of an optimal reference; None: v_ref of Eq. (31) or constant.
    ``dry_mass``: each lander's (N,) under dispersions, for the fuel fraction; None: the scenario's."""
    sin, cos = euler_trig_from_dcm(c_eb)
    v_ref = reference_velocity(s[:, POS], scenario.reference) if ref is None else ref[1]
    gain = scenario.reference.plan_position_gain
    if ref is not None and gain:  # the field about the plan: back towards r_ref horizontally
        v_ref = v_ref.copy()
        v_ref[:, 0:2] -= gain * (s[:, 0:2] - ref[0][:, 0:2])
    v_err = s[:, VEL] - v_ref
    obs = np.empty((s.shape[0], frame_dim(scenario)), dtype=np.float32)
    obs[:, 0:3] = np.einsum("nij,nj->ni", c_eb, v_err)  # dv_b, Eq. (37)
    obs[:, 3:9:2] = sin
    obs[:, 4:9:2] = cos
    obs[:, 9:12] = s[:, RATE]
    obs[:, 12:16] = s[:, QUAT]
    o, extra = scenario.observation, OBS_DIM
    if o.position:
        obs[:, extra : extra + 3] = s[:, POS] / o.position_scale
        extra += 3
    if o.mass:
        lander = scenario.lander
        obs[:, extra] = (s[:, MASS] - (lander.dry_mass if dry_mass is None else dry_mass)) / lander.fuel_mass
        extra += 1
    if o.plan:
        obs[:, extra : extra + 3] = (s[:, POS] - ref[0]) / o.plan_error_scale
        obs[:, extra + 3 : extra + 6] = np.einsum("nij,nj->ni", c_eb, ref[2]) / scenario.world.gravity
    obs[:, memory_start(scenario) :] = 0.0  # the env's memory: fill_memory
    return obs, cos, v_err


def fill_memory(obs: np.ndarray, scenario: ScenarioConfig, last_action: np.ndarray, dispersed: Dispersed | None,
                time: np.ndarray, idx=slice(None)) -> np.ndarray:
    """Fill ``obs``'s last columns for landers ``idx`` from what the env remembers rather than the
    state: the policy's previous action (``last_action``, theirs), and which thruster is out
    (dispersions' engine_out). The flag is exact, like the baseline's knowledge: ``off``, before the
    first period that starts at or after the failure time (the first without thrust); ``stuck``, one
    period later, once the thrust it holds is set, so that a policy cannot choose it."""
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
    return obs
