"""The paper's MDP (Section 3) over a batch of landers: actions, observations,
reward, termination and resets around the pure dynamics of :mod:`softland.sim`.

One lander is ``num_envs=1`` of the same code. Episodes that end are reset in
the same call (Gymnasium's same-step autoreset): the returned observation is the
new episode's first, and ``info["final_obs"]`` holds the one the episode ended on.
"""

from __future__ import annotations

import dataclasses
import math
from typing import NamedTuple

import numpy as np

from softland.config import ConfigError
from softland.env import dispersions as disp
from softland.env import kernel as compiled
from softland.env.draws import LanderDraws
from softland.env.outcome import Outcome
from softland.env.planning import Planner, PlanStart, PlanTrack
from softland.env.reference import PlanReference, reference_velocity
from softland.env.reward import REWARD_TERMS, reward_terms
from softland.env.wind import WindParams, wind_force
from softland.scenario import ScenarioConfig, load_scenario
from softland.sim.dynamics import MASS, POS, QUAT, RATE, STATE_DIM, VEL, LanderParams, flow, fuel_limited_thrust, make_params, rk4_step
from softland.sim.rotation import dcm_earth_to_body, euler_trig_from_dcm
from softland.sim.thrusters import thrust_from_action

OBS_DIM = 16  # Eq. (38); scenario.observation can append position, fuel, the plan and the memory (observation_dim)
ACT_DIM = 6


# the optional blocks after Eq. (38), in their order, and their widths (``observation.<name>``)
OBSERVATION_BLOCKS = (("position", 3), ("mass", 1), ("plan", 6), ("previous_action", 6), ("failure", 6))


def observation_blocks(scenario: ScenarioConfig) -> tuple[str, ...]:
    """The optional blocks ``scenario``'s observation has, in their order."""
    return tuple(name for name, _ in OBSERVATION_BLOCKS if getattr(scenario.observation, name))


def observation_dim(scenario: ScenarioConfig) -> int:
    """Length of the observation vector for ``scenario``: Eq. (38) plus the configured extras."""
    return OBS_DIM + sum(width for name, width in OBSERVATION_BLOCKS if getattr(scenario.observation, name))


def _memory_start(scenario: ScenarioConfig) -> int:
    """The first column of the extras the env fills from its own memory (previous action, failure
    flag: the last blocks of the table), after those :func:`observe` computes from the state."""
    memory = sum(width for name, width in OBSERVATION_BLOCKS if name in ("previous_action", "failure") and getattr(scenario.observation, name))
    return observation_dim(scenario) - memory


def observation_bound(scenario: ScenarioConfig) -> np.ndarray:
    """|obs_i| <= bound_i for the layout of :func:`observation_dim`: dv_b, (p, q, r), the position
    and the plan's terms are unbounded; sines, cosines, the quaternion, the fuel fraction, the
    previous action and the failure flag lie in [-1, 1]."""
    o = scenario.observation
    bound = np.full(observation_dim(scenario), np.inf, dtype=np.float32)
    bound[3:9] = bound[12:OBS_DIM] = 1.0
    if o.mass:
        bound[OBS_DIM + 3 * o.position] = 1.0
    bound[_memory_start(scenario):] = 1.0
    return bound


def episode_steps(scenario: ScenarioConfig) -> int:
    """Control periods in an episode that runs to T_f: the first k with k dt >= T_f (see :func:`classify`)."""
    return math.ceil((scenario.sim.t_final - 1e-9) / scenario.sim.dt - 1e-9)


def observe(s: np.ndarray, c_eb: np.ndarray, scenario: ScenarioConfig, ref=None, dry_mass=None):
    """Eq. (38) for states ``s`` (N, 14) with C_e^b ``c_eb``, and what the rest of the step
    reuses: (obs (N, obs_dim) float32, cos of the Euler angles (N, 3), v - v_ref (N, 3)).
    The memory columns (``observation.previous_action``, ``observation.failure``) come back as
    zeros: :meth:`VectorLanderEnv.remember` fills them.
    ``ref``: (r_ref, v_ref, u_ref) of an optimal reference; None: v_ref of Eq. (31) or constant.
    ``dry_mass``: each lander's (N,) under dispersions, for the fuel fraction; None: the scenario's."""
    sin, cos = euler_trig_from_dcm(c_eb)
    v_ref = reference_velocity(s[:, POS], scenario.reference) if ref is None else ref[1]
    gain = scenario.reference.plan_position_gain
    if ref is not None and gain:  # the field about the plan: back towards r_ref horizontally
        v_ref = v_ref.copy()
        v_ref[:, 0:2] -= gain * (s[:, 0:2] - ref[0][:, 0:2])
    v_err = s[:, VEL] - v_ref
    obs = np.empty((s.shape[0], observation_dim(scenario)), dtype=np.float32)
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
    obs[:, _memory_start(scenario) :] = 0.0  # the env's memory, VectorLanderEnv.remember
    return obs, cos, v_err


class Ending(NamedTuple):
    """How each lander's step ended: Eq. (30)'s soft landing, Eq. (33)'s crash and the rest."""

    outcome: np.ndarray  # (N,) int8 Outcome codes; RUNNING where the episode goes on
    landed: np.ndarray  # (N,) bool, Eq. (30): earns lambda
    failed: np.ndarray  # (N,) bool, terminated but not landed: charged eta
    terminated: np.ndarray
    truncated: np.ndarray
    speed: np.ndarray  # (N,) |v|, m/s


def classify(s: np.ndarray, cos_euler: np.ndarray, exhausted: np.ndarray, t: np.ndarray, scenario: ScenarioConfig) -> Ending:
    """Eqs. (30) and (33) on the states after a step; ``exhausted``: the fuel ran out in it."""
    lim = scenario.limits
    touchdown = s[:, POS][:, 2] < 0.0
    speed = np.sqrt(np.einsum("ni,ni->n", s[:, VEL], s[:, VEL]))
    cos_tilt = np.minimum(cos_euler[:, 0], cos_euler[:, 1])  # cos of the larger of |phi|, |theta|
    soft = (
        touchdown
        & (s[:, VEL][:, 2] < 0.0)
        & (speed < lim.touchdown_speed)
        & (cos_tilt > np.cos(np.deg2rad(lim.touchdown_attitude_deg)))
        & (np.sqrt(np.einsum("ni,ni->n", s[:, RATE], s[:, RATE])) < lim.touchdown_rate)
    )
    if lim.touchdown_yaw_deg is not None:
        soft &= cos_euler[:, 2] > np.cos(np.deg2rad(lim.touchdown_yaw_deg))
    attitude_crash = ~touchdown & (cos_tilt < np.cos(np.deg2rad(lim.crash_attitude_deg)))
    out_of_fuel = ~touchdown & ~attitude_crash & exhausted
    terminated = touchdown | attitude_crash | out_of_fuel
    timed_out = ~terminated & (t >= scenario.sim.t_final - 1e-9)
    if scenario.sim.timeout == "fail":
        terminated, truncated = terminated | timed_out, np.zeros_like(timed_out)
    else:
        truncated = timed_out
    outcome = np.zeros(s.shape[0], dtype=np.int8)
    outcome[soft] = Outcome.LANDED
    outcome[touchdown & ~soft] = Outcome.HARD_LANDING
    outcome[attitude_crash] = Outcome.ATTITUDE_CRASH
    outcome[out_of_fuel] = Outcome.OUT_OF_FUEL
    outcome[timed_out] = Outcome.TIMEOUT
    return Ending(outcome, soft, terminated & ~soft, terminated, truncated, speed)


def _copy_tree(x):
    """A copy of nested NamedTuples of arrays (None stays None)."""
    if x is None or isinstance(x, (float, int)):
        return x
    if isinstance(x, list):
        return [_copy_tree(a) for a in x]
    if isinstance(x, tuple):
        return type(x)(*(_copy_tree(a) for a in x))
    return x.copy()


def _flatten(d: disp.Dispersed | None) -> list | None:
    """Dispersed as a plain list (checkpoints hold plain data)."""
    return None if d is None else [d.wet_mass, list(d.params), *d[2:]]


def _unflatten(x: list | None) -> disp.Dispersed | None:
    if x is None:
        return None
    x = _copy_tree(list(x))
    return disp.Dispersed(x[0], LanderParams(*x[1]), *x[2:])


def resolve_kernel(kernel: str) -> str:
    """The step kernel that ``sim.kernel`` names: "auto" is numba where installed, else NumPy."""
    if kernel not in ("auto", "numpy", "numba"):
        raise ConfigError("sim.kernel", f"must be 'auto', 'numpy' or 'numba', got {kernel!r}")
    if kernel == "numba" and not compiled.AVAILABLE:
        raise ConfigError("sim.kernel", "numba needs numba: pip install 'softland-rl[fast]', or set sim.kernel: numpy")
    return ("numba" if compiled.AVAILABLE else "numpy") if kernel == "auto" else kernel


def with_kernel(scenario: ScenarioConfig, kernel: str) -> ScenarioConfig:
    """``scenario`` with ``sim.kernel`` set to the kernel that runs it (what records name)."""
    return scenario if scenario.sim.kernel == kernel else dataclasses.replace(scenario, sim=dataclasses.replace(scenario.sim, kernel=kernel))


class VectorLanderEnv:
    """N landers stepped together. Arrays in, arrays out; no Gymnasium needed.

    step(action (N, 6) in [-1, 1]) -> obs (N, obs_dim) float32 (Eq. 38: 16 values), reward (N,), terminated (N,),
    truncated (N,), info. Actions outside [-1, 1] are clipped; NaN/inf or a wrong
    shape raise ValueError.

    ``kernel``: how a step is computed (``scenario.sim.kernel`` unless given). ``"numpy"``: the
    array functions of :mod:`softland.sim` and this module, the reference; ``"numba"``: the same
    arithmetic compiled into one loop (:mod:`softland.env.kernel`, the ``fast`` extra), equal to
    rounding and several times faster; ``"auto"``: numba where installed. ``self.kernel`` and
    ``self.scenario.sim.kernel`` say which one runs.

    ``planner`` (``reference.mode: optimal``): what solves each reset's plan; by default a
    :class:`~softland.env.planning.Planner` here, or a :class:`~softland.env.planning.PlanPool`
    that solves each lander's next plan in worker processes while it flies (the same plans).
    """

    def __init__(self, num_envs: int = 1, scenario: ScenarioConfig | None = None, plan_memo: dict | None = None, kernel: str | None = None,
                 planner: Planner | None = None):
        if not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise ValueError(f"num_envs must be a positive integer, got {num_envs!r}")
        scenario = scenario if scenario is not None else load_scenario()
        self.kernel = resolve_kernel(scenario.sim.kernel if kernel is None else kernel)
        self.scenario = with_kernel(scenario, self.kernel)
        self.dispersions = self.scenario.dispersions if self.scenario.dispersions.active else None
        self.num_envs = int(num_envs)
        self.params = make_params(self.scenario)
        self.obs_dim, self.act_dim = observation_dim(self.scenario), ACT_DIM
        self.state = np.zeros((self.num_envs, STATE_DIM), order="F")  # columns contiguous, see sim.dynamics
        self.time = np.zeros(self.num_envs)
        self.wind: WindParams | None = None
        self.draws = LanderDraws(self.scenario, self.params, self.num_envs, episode_steps(self.scenario))
        self.dispersed: disp.Dispersed | None = None  # dispersions: each lander of the current episodes
        self._commands = None  # dispersions.delay_steps: the commands still on their way (N, delay, 6)
        self.last_action = np.zeros((self.num_envs, ACT_DIM))  # observation.previous_action: the policy's last action, clipped; else zeros
        # reference.mode optimal: each lander's plan; plan_memo: plans by their inputs and start, for envs that fly the same landers
        self.plans = PlanTrack(self.scenario, self.num_envs, planner, plan_memo) if self.scenario.reference.mode == "optimal" else None
        self.retired = np.zeros(self.num_envs, dtype=bool)  # landers whose next episodes no longer matter
        if self.kernel == "numba":
            self._constants = compiled.kernel_constants(self.scenario, self.params, self.plans.descent if self.plans is not None else 0.0)
            self._shared_lander = compiled.lander_arrays(self.params)
            self._no_plan = PlanReference(np.zeros(1), *(np.zeros((1, 2, 3)) for _ in range(3)))

    @property
    def planner(self) -> Planner | None:
        """reference.mode optimal: what solves the plans (a PlanPool solves the next ones ahead)."""
        return None if self.plans is None else self.plans.planner

    @property
    def plan(self) -> PlanReference | None:
        """reference.mode optimal: each lander's plan."""
        return None if self.plans is None else self.plans.plan

    @plan.setter
    def plan(self, plan: PlanReference) -> None:
        self.plans.plan = plan

    def retire(self, mask: np.ndarray) -> None:
        """Landers whose later episodes nobody records (an evaluation's, from its reset on): their resets
        skip the optimal reference's solve and fly the straight descent instead, and keep their
        dispersions' draws."""
        self.retired = np.asarray(mask, dtype=bool).copy()

    # ------------------------------------------------------------------ resets
    def reset(self, seed: int | None = None) -> tuple[np.ndarray, dict]:
        """Reset every lander. ``seed`` gives lander i the generator SeedSequence(seed).spawn(N)[i]."""
        if seed is not None or self.draws.rngs is None:
            self.draws.seed(seed)
        self._reset_where(np.ones(self.num_envs, dtype=bool))
        return self.observe(), {}

    def _reset_where(self, mask: np.ndarray) -> None:
        idx = np.flatnonzero(mask)
        if idx.size == 0:
            return
        start, s = self.draws.starts(idx), self.state
        s[idx, POS] = start.position
        s[idx, VEL] = start.velocity
        s[idx, QUAT] = start.quaternion
        s[idx, 10:12] = start.rates  # p, q; r = 0
        s[idx, 12] = 0.0
        s[idx, MASS] = self.scenario.lander.wet_mass
        wind = start.wind
        self.last_action[idx] = 0.0
        if self.dispersions is not None:
            self._disperse_where(idx)
            s[idx, MASS] = self.dispersed.wet_mass[idx]
            wind = WindParams(*(a * self.dispersions.wind_scale for a in wind[:2]), *wind[2:])
        if self.wind is None:
            self.wind = WindParams(*(np.zeros((self.num_envs,) + a.shape[1:]) for a in wind))
        for full, part in zip(self.wind, wind):
            full[idx] = part
        self.time[idx] = 0.0
        if self.plans is not None:
            self.plans.start(idx, [PlanStart(row[POS], row[VEL], float(row[MASS])) for row in s[idx]], self.retired, self.draws.next_starts)

    def _disperse_where(self, idx: np.ndarray) -> None:
        """Draw the landers of ``idx`` for their new episodes (softland.env.dispersions); retired
        landers keep their last draws."""
        if self.dispersed is not None:
            idx = idx[~self.retired[idx]]
            if idx.size == 0:
                return
        else:
            self._commands = np.zeros((self.num_envs, self.dispersions.delay_steps, ACT_DIM))
        self.dispersed = disp.refresh(self.dispersed, idx, self.draws.dispersions(idx), self.dispersions, self.scenario, self.params,
                                      self.num_envs)
        self._commands[idx] = 0.0

    def _episode_step(self) -> np.ndarray:
        """Each lander's control periods flown in its episode so far (N,)."""
        return np.rint(self.time / self.scenario.sim.dt).astype(np.int64)

    def reference(self, idx=slice(None)):
        """(r_ref, v_plan, u_ref) of an optimal reference for landers ``idx`` now; None for the other modes.
        :func:`observe` turns v_plan into v_ref (``reference.plan_position_gain``)."""
        if self.plan is None:
            return None
        return self.plans.reference(self.time, idx, self.params.gravity)

    def state_dict(self) -> dict:
        """Everything needed to continue bit for bit: states, clocks, wind, generators."""
        return {
            "state": self.state.copy(),
            "time": self.time.copy(),
            "wind": [a.copy() for a in self.wind] if self.wind is not None else None,
            **self.draws.state_dict(),  # rngs, dispersion_rngs
            "dispersed": _flatten(_copy_tree(self.dispersed)),
            "commands": None if self._commands is None else self._commands.copy(),
            "last_action": self.last_action.copy(),
            "plan": [a.copy() for a in self.plan] if self.plan is not None else None,
        }

    def load_state_dict(self, d: dict) -> None:
        if d["state"].shape != self.state.shape:
            raise ValueError(f"env state has shape {d['state'].shape}, this env needs {self.state.shape}")
        self.state = np.asfortranarray(d["state"])
        self.time = d["time"].copy()
        self.wind = WindParams(*(a.copy() for a in d["wind"])) if d["wind"] is not None else None
        self.draws.load_state_dict(d)
        if self.plans is not None:
            self.plans.plan = PlanReference(*(a.copy() for a in d["plan"])) if d.get("plan") is not None else None
            self.plans.forget_announced()  # the next starts told before this state was loaded are not this state's
        self.dispersed = _unflatten(d.get("dispersed"))
        self._commands = None if d.get("commands") is None else d["commands"].copy()
        self.last_action = d["last_action"].copy() if d.get("last_action") is not None else np.zeros_like(self.last_action)

    # ------------------------------------------------------------ observation
    def observe(self, idx=slice(None)) -> np.ndarray:
        """Eq. (38) for the current states of landers ``idx``, as their navigation reports them."""
        s = self.state[idx]
        dry = None
        if self.dispersed is not None:
            d = self.dispersed
            s = disp.observed_state(s, d._replace(nav_noise=None if d.nav_noise is None else d.nav_noise[idx]), self._episode_step()[idx],
                                    self.dispersions)
            dry = d.params.dry_mass[idx]
        return self.remember(observe(s, dcm_earth_to_body(s[:, QUAT]), self.scenario, self.reference(idx), dry)[0], idx)

    def remember(self, obs: np.ndarray, idx=slice(None)) -> np.ndarray:
        """Fill ``obs``'s last columns for landers ``idx`` from what the env remembers rather than the
        state: the policy's previous action, and which thruster is out (dispersions' engine_out).
        The flag is exact, like the baseline's knowledge: ``off``, before the first period that starts
        at or after the failure time (the first without thrust); ``stuck``, one period later, once the
        thrust it holds is set, so that a policy cannot choose it."""
        o, col = self.scenario.observation, _memory_start(self.scenario)
        if o.previous_action:
            obs[:, col : col + ACT_DIM] = self.last_action[idx]
            col += ACT_DIM
        if o.failure:
            obs[:, col : col + ACT_DIM] = 0.0
            if self.dispersed is not None:
                late = self.scenario.sim.dt if self.dispersions.engine_out.mode == "stuck" else 0.0
                rows = np.flatnonzero(disp.thruster_out(self.dispersed, self.time - late)[idx])
                obs[rows, col + self.dispersed.failed[idx][rows]] = 1.0
        return obs

    # ------------------------------------------------------------------- step
    def check_action(self, action) -> np.ndarray:
        """Validate an action batch; return it as float64, clipped to [-1, 1]."""
        a = np.asarray(action, dtype=np.float64)
        if a.shape != (self.num_envs, ACT_DIM):
            raise ValueError(f"action must have shape ({self.num_envs}, {ACT_DIM}), got {a.shape}")
        if not np.isfinite(a).all():
            bad = np.argwhere(~np.isfinite(a))[0]
            raise ValueError(f"action contains NaN or inf (lander {bad[0]}, thruster {bad[1]}: {a[tuple(bad)]})")
        return np.clip(a, -1.0, 1.0)

    def step(self, action):
        """Thrust (Eq. 39, fuel-limited), dynamics, observation (Eq. 38), ending (Eqs. 30, 33),
        reward (Eqs. 30-36), then same-step autoreset of the landers whose episode ended."""
        if self.draws.rngs is None:
            raise RuntimeError("call reset() before step()")
        if self.kernel == "numba":
            return self._finish(*self._step_compiled(action), action)
        action = self.check_action(action)
        cfg = self.scenario
        dt = cfg.sim.dt
        params, thrust = self.params, thrust_from_action(action, cfg.lander)
        if self.dispersed is not None:
            params = self.dispersed.params
            if self._commands.shape[1]:  # the command given delay_steps periods ago takes effect now
                thrust = thrust_from_action(self._commands[:, 0], cfg.lander)
                self._commands = np.concatenate([self._commands[:, 1:], action[:, None]], axis=1)
            thrust = disp.actual_thrust(thrust, self.dispersed, self._episode_step(), self.time, self.dispersions)
        thrust, exhausted = fuel_limited_thrust(thrust, self.state[:, MASS], params, dt)
        ext = wind_force(self.wind, self.time) if cfg.wind.enabled else np.zeros((self.num_envs, 3))
        s = self.state = rk4_step(self.state, thrust, ext, params, dt, cfg.sim.substeps)
        self.time = self.time + dt
        ref = self.reference()
        obs, cos_euler, v_err = observe(s, dcm_earth_to_body(s[:, QUAT]), cfg, ref, None if self.dispersed is None else params.dry_mass)
        if self.dispersed is not None and self.dispersed.nav_noise is not None:  # the policy sees the navigation's state;
            obs = self.observe()  # the ending and the reward the true one
        end = classify(s, cos_euler, exhausted, self.time, cfg)
        mass_rate = flow(thrust, params.exhaust_velocity)
        r_err = 0.0 if ref is None else np.linalg.norm(s[:, POS] - ref[0], axis=1)
        touchdown = (end.outcome == Outcome.LANDED) | (end.outcome == Outcome.HARD_LANDING)
        terms = reward_terms(np.sqrt(np.einsum("ni,ni->n", v_err, v_err)), mass_rate, end.landed, end.failed, cfg.reward,
                             r_err, np.where(touchdown, np.hypot(s[:, 0], s[:, 1]), 0.0))
        reward = sum(terms[k] for k in REWARD_TERMS)
        return self._finish(obs, reward, end, terms, mass_rate, thrust, action)

    def _step_compiled(self, action):
        """:meth:`step`'s arithmetic in one call of :func:`softland.env.kernel.step_kernel`, which also
        clips the action and finds NaN/inf in it (then :meth:`check_action` names it, nothing changed)."""
        n = self.num_envs
        a = np.asarray(action, dtype=np.float64)
        if a.shape != (n, ACT_DIM):
            self.check_action(a)
        lander = self._shared_lander
        if self.dispersed is not None:
            lander = compiled.lander_arrays(self.params, self.dispersed)
            if self._commands.shape[1]:  # the command given delay_steps periods ago takes effect now
                a = self.check_action(a)
                a, self._commands = self._commands[:, 0].copy(), np.concatenate([self._commands[:, 1:], a[:, None]], axis=1)
        state, time = np.empty((n, STATE_DIM), order="F"), np.empty(n)
        obs, thrust, terms = np.empty((n, self.obs_dim), dtype=np.float32), np.empty((n, ACT_DIM)), np.empty((n, len(REWARD_TERMS)))
        reward, outcome, flags, speed, mass_rate = np.empty(n), np.empty(n, dtype=np.int8), np.empty((n, 4), dtype=bool), np.empty(n), np.empty(n)
        plan = self.plan if self.plan is not None else self._no_plan
        bad = compiled.step_kernel(self.state, self.time, a, *self.wind, self._constants, *plan, *lander,
                                   state, time, obs, thrust, terms, reward, outcome, flags, speed, mass_rate)
        if bad >= 0:
            self.check_action(a)
        self.state, self.time = state, time
        end = Ending(outcome, flags[:, 0], flags[:, 1], flags[:, 2], flags[:, 3], speed)
        return obs, reward, end, dict(zip(REWARD_TERMS, terms.T)), mass_rate, thrust

    def _finish(self, obs, reward, end: Ending, terms: dict, mass_rate, thrust, action):
        """The step's info, and the autoreset of the landers whose episode ended; ``action``: the
        policy's (valid by now), for the observation's memory."""
        s, cfg = self.state, self.scenario
        o = cfg.observation
        if o.previous_action:
            self.last_action = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
        if o.previous_action or o.failure:  # nothing to fill otherwise: keep the step's hot path as it was
            self.remember(obs)
        info = {"reward_terms": terms, "outcome": end.outcome, "mass_rate": mass_rate, "thrust": thrust}
        done = end.terminated | end.truncated
        if done.any():
            info.update(
                final_obs=obs.copy(),
                landing_error=np.hypot(s[:, 0], s[:, 1]),  # x, y
                final_position=s[:, POS].copy(),
                final_state=s.copy(),  # the state at the end, before the autoreset replaces it
                touchdown_speed=end.speed,
                fuel_used=(cfg.lander.wet_mass if self.dispersed is None else self.dispersed.wet_mass) - s[:, MASS],
                flight_time=self.time.copy(),
            )
            obs = self._autoreset(done, obs)
        return obs, reward, end.terminated, end.truncated, info

    def _autoreset(self, done: np.ndarray, obs: np.ndarray) -> np.ndarray:
        """Same-step autoreset: fresh landers where ``done``, their first observation in ``obs``."""
        self._reset_where(done)
        obs[done] = self.observe(done)
        return obs
