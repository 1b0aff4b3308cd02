"""The step's NumPy oracle: :func:`softland.env.kernel._step`'s arithmetic written again in array
functions over a batch of landers, composed from the physics of :mod:`softland.sim`.

The library steps its landers with one implementation (:mod:`softland.env.kernel`). These functions
are its second, independent writing, column by column rather than lander by lander, and
``tests/test_kernel.py`` holds the two to each other to rounding over every scenario option.
:func:`oracle_env` is an env that steps with it.
"""

from __future__ import annotations

import numpy as np

from softland.env.dispersions import Dispersed, thruster_out
from softland.env.navigation import Navigation
from softland.env.observation import OBS_DIM, frame_dim, memory_start
from softland.env.outcome import Ending, Outcome
from softland.env.reference import PlanReference, reference_velocity
from softland.env.reward import REWARD_TERMS
from softland.env.vector import VectorLanderEnv
from softland.env.wind import WindParams
from softland.scenario import DispersionConfig, RewardConfig, ScenarioConfig
from softland.sim.dynamics import MASS, POS, QUAT, RATE, VEL, flow, fuel_limited_thrust, rk4_step
from softland.sim.rotation import dcm_earth_to_body, euler_trig_from_dcm, quat_multiply
from softland.sim.thrusters import rcs_couple, thrust_from_action


def control_periods(time: np.ndarray, dt: float) -> np.ndarray:
    """Each lander's control periods flown in its episode so far, from its clock."""
    return np.rint(time / dt).astype(np.int64)


def wind_force(w: WindParams, t: np.ndarray) -> np.ndarray:
    """Surface-frame wind force (N, 3) at times t (N,), the sine in float32 as the kernel's."""
    arg = (w.omega[:, :, None] * t[:, None, None] + w.phase).astype(np.float32)
    out = np.zeros((t.shape[0], 3))
    out[:, :2] = w.steady + np.einsum("nkj,nkj->nj", w.amplitude, np.sin(arg))
    return out


def plan_reference(plan: PlanReference, t: np.ndarray, touchdown_speed: float, gravity: float):
    """(r_ref, v_ref, u_ref), each (N, 3), of every lander's plan at its time t (linear between
    nodes). Past its end a plan goes on straight down at the touchdown speed, thrust balancing gravity."""
    n, k = plan.position.shape[0], plan.position.shape[1] - 1
    step = np.maximum(plan.final_time, 1e-9) / k
    x = np.clip(t / step, 0.0, k)
    i = np.minimum(x.astype(np.int64), k - 1)
    f = (x - i)[:, None]
    rows = np.arange(n)
    out = [a[rows, i] * (1 - f) + a[rows, i + 1] * f for a in (plan.position, plan.velocity, plan.acceleration)]
    past = (t > plan.final_time) | (plan.final_time <= 0)  # a lander without a feasible plan descends at once
    if past.any():
        out[0][past] = np.stack([np.zeros(past.sum()), np.zeros(past.sum()), -touchdown_speed * (t[past] - plan.final_time[past])], 1)
        out[1][past] = (0.0, 0.0, -touchdown_speed)
        out[2][past] = (0.0, 0.0, gravity)
    return tuple(out)


def observe(s: np.ndarray, c_eb: np.ndarray, scenario: ScenarioConfig, ref=None, dry_mass=None):
    """Eq. (38) for states ``s`` (N, 14) with C_e^b ``c_eb``: (obs (N, frame_dim) float32, cos of the
    Euler angles (N, 3), v - v_ref (N, 3)); the memory columns zero. ``ref``: (r_ref, v_ref, u_ref) of
    an optimal reference; ``dry_mass``: each lander's (N,) under dispersions, else the scenario's."""
    sin, cos = euler_trig_from_dcm(c_eb)
    v_ref = reference_velocity(s[:, POS], scenario.reference) if ref is None else ref[1]
    gain = scenario.reference.plan_position_gain
    if ref is not None and gain:
        v_ref = v_ref.copy()
        v_ref[:, 0:2] -= gain * (s[:, 0:2] - ref[0][:, 0:2])
    v_err = s[:, VEL] - v_ref
    obs = np.empty((s.shape[0], frame_dim(scenario)), dtype=np.float32)
    obs[:, 0:3] = np.einsum("nij,nj->ni", c_eb, v_err)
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
    if o.stopping_speed:
        obs[:, extra] = np.sqrt(2.0 * scenario.world.gravity * np.maximum(s[:, POS][:, 2], 0.0)) / 10.0
        extra += 1
    if o.plan:
        obs[:, extra : extra + 3] = (s[:, POS] - ref[0]) / o.plan_error_scale
        obs[:, extra + 3 : extra + 6] = np.einsum("nij,nj->ni", c_eb, ref[2]) / scenario.world.gravity
    obs[:, memory_start(scenario) :] = 0.0
    return obs, cos, v_err


def classify(s: np.ndarray, cos_euler: np.ndarray, exhausted: np.ndarray, scenario: ScenarioConfig) -> Ending:
    """Eqs. (30) and (33) on the states after a step; ``exhausted``: the fuel ran out in it (the time
    limit is the env's layer after the step)."""
    lim = scenario.limits
    touchdown = s[:, POS][:, 2] < 0.0
    speed = np.sqrt(np.einsum("ni,ni->n", s[:, VEL], s[:, VEL]))
    cos_tilt = np.minimum(cos_euler[:, 0], cos_euler[:, 1])
    soft = (touchdown & (s[:, VEL][:, 2] < 0.0) & (speed < lim.touchdown_speed)
            & (cos_tilt > np.cos(np.deg2rad(lim.touchdown_attitude_deg)))
            & (np.sqrt(np.einsum("ni,ni->n", s[:, RATE], s[:, RATE])) < lim.touchdown_rate))
    if lim.touchdown_yaw_deg is not None:
        soft &= cos_euler[:, 2] > np.cos(np.deg2rad(lim.touchdown_yaw_deg))
    attitude_crash = ~touchdown & (cos_tilt < np.cos(np.deg2rad(lim.crash_attitude_deg)))
    out_of_fuel = ~touchdown & ~attitude_crash & exhausted
    terminated = touchdown | attitude_crash | out_of_fuel
    outcome = np.zeros(s.shape[0], dtype=np.int8)
    outcome[soft] = Outcome.LANDED
    outcome[touchdown & ~soft] = Outcome.HARD_LANDING
    outcome[attitude_crash] = Outcome.ATTITUDE_CRASH
    outcome[out_of_fuel] = Outcome.OUT_OF_FUEL
    return Ending(outcome, soft, terminated & ~soft, terminated, np.zeros_like(terminated), speed)


def reward_terms(velocity_error, mass_rate, landed, crashed, cfg: RewardConfig, position_error=0.0, touchdown_distance=0.0) -> dict:
    """Each term of Eq. (36) per lander, and the precision task's two."""
    ones = np.ones(velocity_error.shape)
    return {"goal": cfg.goal * landed, "velocity": cfg.velocity * velocity_error, "crash": cfg.crash * crashed,
            "fuel": cfg.fuel * mass_rate, "constant": np.full(velocity_error.shape, cfg.constant),
            "position": cfg.position * position_error * ones, "landing_error": cfg.landing_error * touchdown_distance * ones}


def actual_thrust(commanded: np.ndarray, d: Dispersed, step: np.ndarray, time: np.ndarray, cfg: DispersionConfig) -> np.ndarray:
    """What the thrusters give (N, 6): gain x command x (1 + noise); a failed thruster 0 N or, stuck,
    the thrust it gave when it failed (updates ``d.stuck``)."""
    thrust = commanded * d.gain
    if d.thrust_noise is not None:
        k = np.minimum(step, d.thrust_noise.shape[1] - 1)
        thrust = thrust * (1.0 + cfg.thrust_noise_pct / 100.0 * d.thrust_noise[np.arange(len(k)), k].astype(np.float64))
    np.maximum(thrust, 0.0, out=thrust)
    down = np.flatnonzero(thruster_out(d, time))
    if down.size:
        j = d.failed[down]
        if cfg.engine_out.mode == "off":
            thrust[down, j] = 0.0
        else:
            new = np.isnan(d.stuck[down])
            d.stuck[down[new]] = thrust[down[new], j[new]]
            thrust[down, j] = d.stuck[down]
    return thrust


def observed_state(s: np.ndarray, d: Dispersed, step: np.ndarray, cfg: DispersionConfig) -> np.ndarray:
    """The state the navigation reports (N, 14): the true one plus this period's noise on position,
    velocity, attitude (a small body-frame rotation) and rates; mass is exact."""
    if d.nav_noise is None:
        return s
    n = cfg.nav_noise
    k = np.minimum(step, d.nav_noise.shape[1] - 1)
    e = d.nav_noise[np.arange(len(k)), k].astype(np.float64)
    out = s.copy()
    out[:, 0:3] += n.position_m * e[:, 0:3]
    out[:, 3:6] += n.velocity_mps * e[:, 3:6]
    half = 0.5 * np.deg2rad(n.attitude_deg) * e[:, 6:9]
    angle = np.linalg.norm(half, axis=1, keepdims=True)
    dq = np.concatenate([np.cos(angle), np.sinc(angle / np.pi) * half], axis=1)  # exp of the rotation vector
    q = quat_multiply(s[:, 6:10], dq)
    out[:, 6:10] = q / np.linalg.norm(q, axis=1, keepdims=True)
    out[:, 10:13] += np.deg2rad(n.rate_dps) * e[:, 9:12]
    return out


class NumpyStep:
    """The step of ``scenario``'s landers of nominal parameters ``params``, called as
    :class:`softland.env.kernel.KernelStep` is."""

    def __init__(self, scenario: ScenarioConfig, params, descent: float):
        self.scenario, self.params, self.descent = scenario, params, descent
        self.writes_stuck = scenario.dispersions.engine_out.mode == "stuck"

    def __call__(self, state, time, action, wind, plan, dispersed):
        action = np.clip(action, -1.0, 1.0)  # as the kernel does (the env clips only where a delay queue holds commands)
        cfg = self.scenario
        dt = cfg.sim.dt
        params, thrust = self.params, thrust_from_action(action[:, :6], cfg.lander)
        if dispersed is not None:
            params = dispersed.params
            thrust = actual_thrust(thrust, dispersed, control_periods(time, dt), time, cfg.dispersions)
        couple = None
        if cfg.lander.rcs.enabled:
            torque, rcs_flow = rcs_couple(action[:, 6], cfg.lander)
            thrust, exhausted, scale = fuel_limited_thrust(thrust, state[:, MASS], params, dt, rcs_flow)
            couple = (torque * scale, rcs_flow * scale)
        else:
            thrust, exhausted = fuel_limited_thrust(thrust, state[:, MASS], params, dt)
        ext = wind_force(wind, time) if cfg.wind.enabled else np.zeros((state.shape[0], 3))
        s = rk4_step(state, thrust, ext, params, dt, cfg.sim.substeps, couple)
        time = time + dt
        ref = None if plan is None else plan_reference(plan, time, self.descent, self.params.gravity)
        dry = None if dispersed is None else params.dry_mass
        obs, cos_euler, v_err = observe(s, dcm_earth_to_body(s[:, QUAT]), cfg, ref, dry)  # of the true state: the env's navigation layer
        end = classify(s, cos_euler, exhausted, cfg)
        mass_rate = flow(thrust, params.exhaust_velocity) if couple is None else flow(thrust, params.exhaust_velocity) + couple[1]
        r_err = 0.0 if ref is None else np.linalg.norm(s[:, POS] - ref[0], axis=1)
        touchdown = (end.outcome == Outcome.LANDED) | (end.outcome == Outcome.HARD_LANDING)
        terms = reward_terms(np.sqrt(np.einsum("ni,ni->n", v_err, v_err)), mass_rate, end.landed, end.failed, cfg.reward,
                             r_err, np.where(touchdown, np.hypot(s[:, 0], s[:, 1]), 0.0))
        reward = sum(terms[k] for k in REWARD_TERMS)
        return s, time, obs, reward, end, terms, mass_rate, thrust

    def observe(self, state, time, rows, plan, dispersed):
        """Eq. (38) of landers ``rows`` as their navigation reports them (a reset's first observation)."""
        cfg, s, dry = self.scenario, state[rows], None
        ref = None if plan is None else plan_reference(PlanReference(*(a[rows] for a in plan)), time[rows], self.descent, self.params.gravity)
        if dispersed is not None:
            d = dispersed._replace(nav_noise=None if dispersed.nav_noise is None else dispersed.nav_noise[rows])
            s, dry = observed_state(s, d, control_periods(time[rows], cfg.sim.dt), cfg.dispersions), dispersed.params.dry_mass[rows]
        return observe(s, dcm_earth_to_body(s[:, QUAT]), cfg, ref, dry)[0]


def oracle_env(num_envs: int, scenario: ScenarioConfig | None = None, **kwargs) -> VectorLanderEnv:
    """A :class:`VectorLanderEnv` whose steps and observations the NumPy oracle computes (its other
    layers, the time limit among them, are the env's own)."""
    env = VectorLanderEnv(num_envs, scenario, **kwargs)
    env._step = NumpyStep(env.scenario, env.params, env.plans.descent if env.plans is not None else 0.0)
    env.navigation = Navigation(env.scenario, env._step)
    return env
