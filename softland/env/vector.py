"""The paper's MDP (Section 3) over a batch of landers: actions, observations,
reward, termination and resets around the pure dynamics of :mod:`softland.sim`.

One lander is ``num_envs=1`` of the same code. Episodes that end are reset in
the same call (Gymnasium's same-step autoreset): the returned observation is the
new episode's first, and ``info["final_obs"]`` holds the one the episode ended on.
Every ``reset`` and ``step`` also hands out ``info["truth"]`` (:class:`~softland.env.truth.Truth`):
the true state behind the observation, for privileged controllers and evaluation. Nothing
outside ``softland.env`` reads the env's state.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from softland.config import ConfigError
from softland.env import dispersions as disp
from softland.env import kernel as lander_step
from softland.env.draws import LanderDraws
from softland.env.memory import ObservationMemory
from softland.env.navigation import Navigation
from softland.env.observation import ACT_DIM, action_dim, frame_dim, observation_dim
from softland.env.outcome import Ending, episode_steps
from softland.env.planning import Planner, PlanStart, PlanTrack
from softland.env.state import LanderState, StepOutput, advance
from softland.env.time_limit import TimeLimit
from softland.env.truth import truth_now
from softland.env.wind import WindParams
from softland.scenario import ScenarioConfig, load_scenario
from softland.sim.dynamics import MASS, POS, QUAT, STATE_DIM, VEL, make_params


def resolve_kernel(name: str) -> str:
    """How the step runs, as ``sim.kernel`` names it: "numba" compiled, "python" interpreted, "auto"
    numba where installed."""
    if name not in ("auto", "numba", "python"):
        hint = " (the NumPy step is the tests' oracle now; 'python' runs the one step without numba)" if name == "numpy" else ""
        raise ConfigError("sim.kernel", f"must be 'auto', 'numba' or 'python', got {name!r}{hint}")
    if name == "numba" and not lander_step.AVAILABLE:
        raise ConfigError("sim.kernel", "numba needs numba: pip install 'softland-rl[fast]', or set sim.kernel: python")
    return ("numba" if lander_step.AVAILABLE else "python") if name == "auto" else name


def with_kernel(scenario: ScenarioConfig, kernel: str) -> ScenarioConfig:
    """``scenario`` with ``sim.kernel`` set to the kernel that runs it (what records name)."""
    return scenario if scenario.sim.kernel == kernel else dataclasses.replace(scenario, sim=dataclasses.replace(scenario.sim, kernel=kernel))


def checked_action(action, num_envs: int, act_dim: int = ACT_DIM) -> np.ndarray:
    """An action batch for ``num_envs`` landers as float64, clipped to [-1, 1]; a wrong shape or a
    NaN or inf is refused, by lander and thruster."""
    a = np.asarray(action, dtype=np.float64)
    if a.shape != (num_envs, act_dim):
        raise ValueError(f"action must have shape ({num_envs}, {act_dim}), got {a.shape}")
    if not np.isfinite(a).all():
        bad = np.argwhere(~np.isfinite(a))[0]
        raise ValueError(f"action contains NaN or inf (lander {bad[0]}, thruster {bad[1]}: {a[tuple(bad)]})")
    return np.clip(a, -1.0, 1.0)


def ended(state: np.ndarray, time: np.ndarray, end: Ending, wet_mass, obs: np.ndarray) -> dict:
    """The step's info where episodes ended: the observation, state and figures they ended on
    (``wet_mass``: each lander's at its reset, or the scenario's)."""
    return {
        "final_obs": obs.copy(),
        "landing_error": np.hypot(state[:, 0], state[:, 1]),  # x, y
        "final_position": state[:, POS].copy(),
        "final_state": state.copy(),  # the state at the end, before the autoreset replaces it
        "touchdown_speed": end.speed,
        "fuel_used": wet_mass - state[:, MASS],
        "flight_time": time.copy(),
    }


class VectorLanderEnv:
    """N landers stepped together. Arrays in, arrays out; no Gymnasium needed.

    step(action (N, act_dim) in [-1, 1]: the six thrusters, then an RCS's yaw couple where ``lander.rcs``
    has one) -> obs (N, obs_dim) float32 (Eq. 38: 16 values), reward (N,), terminated (N,),
    truncated (N,), info. Actions outside [-1, 1] are clipped; NaN/inf or a wrong
    shape raise ValueError.

    ``kernel``: how the step (:mod:`softland.env.kernel`) runs (``scenario.sim.kernel`` unless
    given): ``"numba"`` compiled (the ``fast`` extra), ``"python"`` interpreted, equal to rounding
    and slower; ``"auto"``: numba where installed. ``self.kernel`` and ``self.scenario.sim.kernel``
    say which one runs.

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
        self.obs_dim, self.act_dim = observation_dim(self.scenario), action_dim(self.scenario)
        # columns contiguous, see sim.dynamics
        self.memory = ObservationMemory(self.scenario, self.act_dim, self.params)  # the previous action, the flags, the history
        self.lander = LanderState(np.zeros((self.num_envs, STATE_DIM), order="F"), np.zeros(self.num_envs), None, None, None,
                                  plan=None, **self.memory.empty(self.num_envs))
        self.draws = LanderDraws(self.scenario, self.params, self.num_envs, episode_steps(self.scenario))
        # reference.mode optimal: each lander's plan; plan_memo: plans by their inputs and start, for envs that fly the same landers
        self.plans = PlanTrack(self.scenario, self.num_envs, planner, plan_memo) if self.scenario.reference.mode == "optimal" else None
        self.retired = np.zeros(self.num_envs, dtype=bool)  # landers whose next episodes no longer matter
        # the layers of a step (composed in step, in this order)
        descent = self.plans.descent if self.plans is not None else 0.0
        self._step = lander_step.KernelStep(self.scenario, self.params, frame_dim(self.scenario), descent, self.kernel)
        self.navigation, self.time_limit = Navigation(self.scenario, self._step), TimeLimit(self.scenario)

    @property
    def state(self) -> np.ndarray:
        """(N, 14): each lander's rigid body and mass now."""
        return self.lander.body

    @property
    def time(self) -> np.ndarray:
        return self.lander.time

    @property
    def dispersed(self) -> disp.Dispersed | None:
        """Dispersions: each lander of the current episodes."""
        return self.lander.dispersed

    @property
    def planner(self) -> Planner | None:
        """reference.mode optimal: what solves the plans (a PlanPool solves the next ones ahead)."""
        return None if self.plans is None else self.plans.planner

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
        everyone = np.ones(self.num_envs, dtype=bool)
        self._reset_where(everyone)
        return self.memory.begin(self.lander, everyone, self.observe()), {"truth": truth_now(self.state, self.time, everyone, self.dispersed)}

    def _reset_where(self, mask: np.ndarray) -> None:
        idx = np.flatnonzero(mask)
        if idx.size == 0:
            return
        start, s = self.draws.starts(idx), self.lander.body  # the reset layer writes the new episodes in place
        s[idx, POS] = start.position
        s[idx, VEL] = start.velocity
        s[idx, QUAT] = start.quaternion
        s[idx, 10:12] = start.rates  # p, q; r = 0
        s[idx, 12] = 0.0
        s[idx, MASS] = self.scenario.lander.wet_mass
        wind = start.wind
        self.memory.forget(self.lander, idx)
        if self.dispersions is not None:
            self._disperse_where(idx)
            s[idx, MASS] = self.dispersed.wet_mass[idx]
            wind = WindParams(*(a * self.dispersions.wind_scale for a in wind[:2]), *wind[2:])
        if self.lander.wind is None:
            self.lander = self.lander._replace(wind=WindParams(*(np.zeros((self.num_envs,) + a.shape[1:]) for a in wind)))
        for full, part in zip(self.lander.wind, wind):
            full[idx] = part
        self.lander.time[idx] = 0.0
        if self.plans is not None:
            plan = self.plans.start(self.lander.plan, idx, [PlanStart(row[POS], row[VEL], float(row[MASS])) for row in s[idx]], self.retired,
                                    self.draws.next_starts)
            self.lander = self.lander._replace(plan=plan)

    def _disperse_where(self, idx: np.ndarray) -> None:
        """Draw the landers of ``idx`` for their new episodes (softland.env.dispersions); retired
        landers keep their last draws."""
        commands = self.lander.commands
        if self.dispersed is not None:
            idx = idx[~self.retired[idx]]
            if idx.size == 0:
                return
        else:
            commands = np.zeros((self.num_envs, self.dispersions.delay_range[1], self.act_dim))
        dispersed = disp.refresh(self.dispersed, idx, self.draws.dispersions(idx), self.dispersions, self.scenario, self.params, self.num_envs)
        commands[idx] = 0.0
        self.lander = self.lander._replace(dispersed=dispersed, commands=commands)

    def state_dict(self) -> dict:
        """Everything needed to continue bit for bit: the landers' state, their generators, plans and memory."""
        return {
            **self.lander.state_dict(),  # state, time, wind, dispersed, commands, last_action, history, plan
            **self.draws.state_dict(),  # rngs, dispersion_rngs
        }

    def load_state_dict(self, d: dict) -> None:
        if d["state"].shape != self.state.shape:
            raise ValueError(f"env state has shape {d['state'].shape}, this env needs {self.state.shape}")
        lander = LanderState.from_state_dict(d)
        empty = self.memory.empty(self.num_envs)
        last_action = empty["last_action"]
        for key, what in (("frames", "an observation history"), ("disturbance", "a disturbance estimate")):
            if (empty[key] is None) != (getattr(lander, key) is None):
                raise ValueError(f"env state {'has' if empty[key] is None else 'lacks'} {what}, which this env "
                                 f"{'does not keep' if empty[key] is None else 'needs'}")
        if self.plans is None and lander.plan is not None:
            raise ValueError("env state holds plans, and this env flies no optimal reference")
        self.lander = lander._replace(last_action=last_action if lander.last_action is None else lander.last_action)
        self.draws.load_state_dict(d)
        if self.plans is not None:
            self.plans.forget_announced()  # the next starts told before this state was loaded are not this state's

    # ------------------------------------------------------------ observation
    def observe(self, idx=slice(None)) -> np.ndarray:
        """Eq. (38) for the current states of landers ``idx``, as their navigation reports them."""
        rows = np.arange(self.num_envs)[idx]
        lander = self.lander
        return self.memory.fill(self._step.observe(lander.body, lander.time, rows, lander.plan, lander.dispersed), lander, idx)

    # ------------------------------------------------------------------- step
    def step(self, action):
        """One control period through the layers, in order: the delay queue and the step (``advance``
        and the kernel: thrust, Eq. 39, fuel-limited; dynamics; Eq. 38 of the true state; the ending,
        Eqs. 30 and 33; the reward, Eqs. 30-36), the navigation (what the policy observes), the time
        limit, then the observation's memory, the info and the same-step autoreset of the landers
        whose episode ended (``_finish``)."""
        if self.draws.rngs is None:
            raise RuntimeError("call reset() before step()")
        lander = self.lander
        delay = lander.dispersed is not None and lander.commands.shape[1]
        if not delay:  # the step clips the action and finds a NaN or inf in it itself
            a = np.asarray(action, dtype=np.float64)
            if a.shape != (self.num_envs, self.act_dim):
                checked_action(a, self.num_envs, self.act_dim)  # refused, naming the shape
        else:
            a = checked_action(action, self.num_envs, self.act_dim)  # with a delay: a NaN or inf is refused before it joins the queue
        stepped = advance(self._step, lander, a)
        if stepped is None:
            checked_action(a, self.num_envs, self.act_dim)  # a NaN or inf, named; nothing changed
        self.lander, out = stepped
        out = self.time_limit(self.lander.time, self.navigation(self.lander, out))
        return self._finish(out, action)

    def _finish(self, out: StepOutput, action):
        """The layers after the step: the observation's memory, the step's info, and the autoreset of the
        landers whose episode ended; ``action``: the policy's (valid by now), for the memory."""
        obs, reward, end, terms, mass_rate, thrust = out
        self.lander, obs = self.memory.after_step(self.lander, obs, action)
        info = {"reward_terms": terms, "outcome": end.outcome, "mass_rate": mass_rate, "thrust": thrust}
        done = end.terminated | end.truncated
        if done.any():
            d = self.lander.dispersed
            info.update(ended(self.lander.body, self.lander.time, end, self.scenario.lander.wet_mass if d is None else d.wet_mass, obs))
            obs = self._autoreset(done, obs)
        lander = self.lander
        info["truth"] = truth_now(lander.body, lander.time, done, lander.dispersed)
        return obs, reward, end.terminated, end.truncated, info

    def _autoreset(self, done: np.ndarray, obs: np.ndarray) -> np.ndarray:
        """Same-step autoreset: fresh landers where ``done``, their first observation in ``obs``."""
        self._reset_where(done)
        obs[done] = self.memory.begin(self.lander, done, self.observe(done))
        return obs
