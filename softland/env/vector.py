"""The paper's MDP (Section 3) over a batch of landers: actions, observations,
reward, termination and resets around the pure dynamics of :mod:`softland.sim`.

One lander is ``num_envs=1`` of the same code. Episodes that end are reset in
the same call (Gymnasium's same-step autoreset): the returned observation is the
new episode's first, and ``info["final_obs"]`` holds the one the episode ended on.
"""

from __future__ import annotations

import enum

import numpy as np

from softland.env.reference import reference_velocity
from softland.env.reward import REWARD_TERMS, reward_terms
from softland.env.wind import WindParams, wind_force, wind_from_uniforms, wind_uniforms
from softland.scenario import ObservationConfig, ScenarioConfig, load_scenario
from softland.sim.dynamics import STATE_DIM, fuel_limited_thrust, make_params, rk4_step
from softland.sim.rotation import dcm_earth_to_body, euler_trig_from_dcm, quat_from_euler
from softland.sim.thrusters import thrust_from_action

OBS_DIM = 16  # Eq. (38); scenario.observation can append position and fuel (obs_dim)
ACT_DIM = 6


def _eq38_dim(o: ObservationConfig) -> int:
    return OBS_DIM - 4 * (not o.quaternion)


def observation_dim(scenario: ScenarioConfig) -> int:
    """Length of the observation vector for ``scenario``: Eq. (38) (less q if so configured) plus
    the configured extras."""
    o = scenario.observation
    return _eq38_dim(o) + 3 * o.position + o.mass + o.time


def observation_bound(scenario: ScenarioConfig) -> np.ndarray:
    """|obs_i| <= bound_i for the layout of :func:`observation_dim`: dv_b, (p, q, r) and the position
    are unbounded; sines, cosines, the quaternion and the fuel and time fractions lie in [-1, 1]."""
    o, eq38 = scenario.observation, _eq38_dim(scenario.observation)
    bound = np.full(observation_dim(scenario), np.inf, dtype=np.float32)
    bound[3:9] = bound[12:eq38] = 1.0
    bound[eq38 + 3 * o.position :] = 1.0
    return bound


class Outcome(enum.IntEnum):
    """How an episode ended (``info["outcome"]``; RUNNING while it goes on)."""

    RUNNING = 0
    LANDED = 1
    HARD_LANDING = 2
    ATTITUDE_CRASH = 3
    OUT_OF_FUEL = 4
    TIMEOUT = 5


OUTCOME_NAMES = {o: o.name.lower() for o in Outcome if o is not Outcome.RUNNING}


def _base_uniforms() -> int:
    return 3 + 3 + 3 + 2  # position, dv_body, euler, (p, q)


class VectorLanderEnv:
    """N landers stepped together. Arrays in, arrays out; no Gymnasium needed.

    step(action (N, 6) in [-1, 1]) -> obs (N, obs_dim) float32 (Eq. 38: 16 values), reward (N,), terminated (N,),
    truncated (N,), info. Actions outside [-1, 1] are clipped; NaN/inf or a wrong
    shape raise ValueError.
    """

    def __init__(self, num_envs: int = 1, scenario: ScenarioConfig | None = None):
        if not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise ValueError(f"num_envs must be a positive integer, got {num_envs!r}")
        self.num_envs = int(num_envs)
        self.scenario = scenario if scenario is not None else load_scenario()
        self.params = make_params(self.scenario)
        self.obs_dim, self.act_dim = observation_dim(self.scenario), ACT_DIM
        self.state = np.zeros((self.num_envs, STATE_DIM), order="F")  # columns contiguous, see sim.dynamics
        self.time = np.zeros(self.num_envs)
        self.wind: WindParams | None = None
        self._rngs: list[np.random.Generator] | None = None
        self._return = np.zeros(self.num_envs)
        self._length = np.zeros(self.num_envs, dtype=np.int64)
        self._exhausted = np.zeros(self.num_envs, dtype=bool)

    # ------------------------------------------------------------------ resets
    def reset(self, seed: int | None = None) -> tuple[np.ndarray, dict]:
        """Reset every lander. ``seed`` gives lander i the generator SeedSequence(seed).spawn(N)[i]."""
        if seed is not None or self._rngs is None:
            children = np.random.SeedSequence(seed).spawn(self.num_envs)
            self._rngs = [np.random.default_rng(c) for c in children]
        self._reset_where(np.ones(self.num_envs, dtype=bool))
        return self.observe(), {}

    def _reset_where(self, mask: np.ndarray) -> None:
        idx = np.flatnonzero(mask)
        if idx.size == 0:
            return
        cfg = self.scenario
        n_base, n_wind = _base_uniforms(), wind_uniforms(cfg.wind)
        u = np.stack([self._rngs[i].random(n_base + n_wind) for i in idx])
        init = cfg.initial
        lo, hi = np.asarray(init.position_low), np.asarray(init.position_high)
        r0 = lo + (hi - lo) * u[:, 0:3]
        lo, hi = np.asarray(init.dv_body_low), np.asarray(init.dv_body_high)
        dv_b = lo + (hi - lo) * u[:, 3:6]
        tilt = np.deg2rad(init.roll_pitch_deg) * (2.0 * u[:, 6:8] - 1.0)
        yaw = np.deg2rad(init.yaw_deg) * (2.0 * u[:, 8] - 1.0)
        q = quat_from_euler(tilt[:, 0], tilt[:, 1], yaw)
        c_eb = dcm_earth_to_body(q)
        v0 = reference_velocity(r0, cfg.reference) + np.einsum("nji,nj->ni", c_eb, dv_b)
        rates = init.rate * (2.0 * u[:, 9:11] - 1.0)
        s = self.state
        s[idx, 0:3] = r0
        s[idx, 3:6] = v0
        s[idx, 6:10] = q
        s[idx, 10:12] = rates
        s[idx, 12] = 0.0
        s[idx, 13] = cfg.lander.wet_mass
        wind = wind_from_uniforms(u[:, n_base:], cfg.wind)
        if self.wind is None:
            self.wind = WindParams(*(np.zeros((self.num_envs,) + a.shape[1:]) for a in wind))
        for full, part in zip(self.wind, wind):
            full[idx] = part
        self.time[idx] = 0.0
        self._return[idx] = 0.0
        self._length[idx] = 0
        self._exhausted[idx] = False

    def state_dict(self) -> dict:
        """Everything needed to continue bit for bit: states, clocks, wind, generators, tallies."""
        return {
            "state": self.state.copy(),
            "time": self.time.copy(),
            "wind": [a.copy() for a in self.wind] if self.wind is not None else None,
            "rngs": [g.bit_generator.state for g in self._rngs] if self._rngs is not None else None,
            "return": self._return.copy(),
            "length": self._length.copy(),
            "exhausted": self._exhausted.copy(),
        }

    def load_state_dict(self, d: dict) -> None:
        if d["state"].shape != self.state.shape:
            raise ValueError(f"env state has shape {d['state'].shape}, this env needs {self.state.shape}")
        self.state = np.asfortranarray(d["state"])
        self.time = d["time"].copy()
        self.wind = WindParams(*(a.copy() for a in d["wind"])) if d["wind"] is not None else None
        if d["rngs"] is not None:
            self._rngs = [np.random.default_rng() for _ in d["rngs"]]
            for g, st in zip(self._rngs, d["rngs"]):
                g.bit_generator.state = st
        self._return, self._length, self._exhausted = d["return"].copy(), d["length"].copy(), d["exhausted"].copy()

    # ------------------------------------------------------------ observation
    def observe(self) -> np.ndarray:
        """Eq. (38) for the current states."""
        return self._observation(self.state, dcm_earth_to_body(self.state[:, 6:10]), self.time)[0]

    def _observation(self, s: np.ndarray, c_eb: np.ndarray, t: np.ndarray):
        sin, cos = euler_trig_from_dcm(c_eb)
        v_err = s[:, 3:6] - reference_velocity(s[:, 0:3], self.scenario.reference)
        dv_b = np.einsum("nij,nj->ni", c_eb, v_err)  # Eq. (37)
        obs = np.empty((s.shape[0], self.obs_dim), dtype=np.float32)
        obs[:, 0:3] = dv_b
        obs[:, 3:9:2] = sin
        obs[:, 4:9:2] = cos
        obs[:, 9:12] = s[:, 10:13]
        o = self.scenario.observation
        if o.quaternion:
            obs[:, 12:16] = s[:, 6:10]
        extra = _eq38_dim(o)
        if o.position:
            obs[:, extra : extra + 3] = s[:, 0:3] / o.position_scale
            extra += 3
        if o.mass:
            lander = self.scenario.lander
            obs[:, extra] = (s[:, 13] - (lander.wet_mass - lander.fuel_mass)) / lander.fuel_mass
            extra += 1
        if o.time:
            obs[:, extra] = 1.0 - t / self.scenario.sim.t_final
        return obs, cos, v_err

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
        if self._rngs is None:
            raise RuntimeError("call reset() before step()")
        a = self.check_action(action)
        cfg = self.scenario
        dt = cfg.sim.dt
        thrust, exhausted = fuel_limited_thrust(thrust_from_action(a, cfg.lander), self.state[:, 13], self.params, dt)
        self._exhausted |= exhausted
        ext = wind_force(self.wind, self.time) if cfg.wind.enabled else np.zeros((self.num_envs, 3))
        s = rk4_step(self.state, thrust, ext, self.params, dt, cfg.sim.substeps)
        self.state = s
        self.time = self.time + dt
        self._length += 1

        c_eb = dcm_earth_to_body(s[:, 6:10])
        obs, cos_euler, v_err = self._observation(s, c_eb, self.time)
        lim = cfg.limits
        touchdown = s[:, 2] < 0.0
        speed = np.sqrt(np.einsum("ni,ni->n", s[:, 3:6], s[:, 3:6]))
        cos_tilt = np.minimum(cos_euler[:, 0], cos_euler[:, 1])  # cos of the larger of |phi|, |theta|
        soft = (
            touchdown
            & (s[:, 5] < 0.0)
            & (speed < lim.touchdown_speed)
            & (cos_tilt > np.cos(np.deg2rad(lim.touchdown_attitude_deg)))
            & (np.sqrt(np.einsum("ni,ni->n", s[:, 10:13], s[:, 10:13])) < lim.touchdown_rate)
        )
        if lim.touchdown_yaw_deg is not None:
            soft &= cos_euler[:, 2] > np.cos(np.deg2rad(lim.touchdown_yaw_deg))
        attitude_crash = ~touchdown & (cos_tilt < np.cos(np.deg2rad(lim.crash_attitude_deg)))
        out_of_fuel = ~touchdown & ~attitude_crash & self._exhausted
        terminated = touchdown | attitude_crash | out_of_fuel
        timed_out = ~terminated & (self.time >= cfg.sim.t_final - 1e-9)
        if cfg.sim.timeout == "fail":
            terminated, truncated = terminated | timed_out, np.zeros_like(timed_out)
        else:
            truncated = timed_out

        mass_rate = thrust @ np.full(ACT_DIM, 1.0 / self.params.exhaust_velocity)
        terms = reward_terms(np.sqrt(np.einsum("ni,ni->n", v_err, v_err)), mass_rate, soft, terminated & ~soft, cfg.reward)
        reward = sum(terms[k] for k in REWARD_TERMS)
        self._return += reward

        outcome = np.zeros(self.num_envs, dtype=np.int8)
        outcome[soft] = Outcome.LANDED
        outcome[touchdown & ~soft] = Outcome.HARD_LANDING
        outcome[attitude_crash] = Outcome.ATTITUDE_CRASH
        outcome[out_of_fuel] = Outcome.OUT_OF_FUEL
        outcome[timed_out] = Outcome.TIMEOUT
        done = terminated | truncated
        info = {"reward_terms": terms, "outcome": outcome, "mass_rate": mass_rate}
        if done.any():
            info.update(
                final_obs=obs.copy(),
                episode_return=self._return.copy(),
                episode_length=self._length.copy(),
                landing_error=np.hypot(s[:, 0], s[:, 1]),
                final_position=s[:, 0:3].copy(),
                touchdown_speed=speed,
                fuel_used=cfg.lander.wet_mass - s[:, 13],
                flight_time=self.time.copy(),
            )
            self._reset_where(done)
            fresh = self.state[done]
            obs[done] = self._observation(fresh, dcm_earth_to_body(fresh[:, 6:10]), self.time[done])[0]
        return obs, reward, terminated, truncated, info
