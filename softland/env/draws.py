"""Each lander's random draws: its own generators, what a new episode takes from them (Table 1's
initial state and the wind, and a dispersion campaign's lander), and what its next episode will take.

Lander i draws from SeedSequence(seed).spawn(N)[i]; its dispersions draw from a grandchild of that
seed, so that a campaign switched on leaves the nominal draws as they are. No lander's draws depend
on the batch size or on the other landers.
"""

from __future__ import annotations

import copy
from typing import NamedTuple

import numpy as np

from softland.env import dispersions as disp
from softland.env.planning import PlanStart
from softland.env.reference import reference_velocity
from softland.env.wind import WindParams, wind_from_uniforms, wind_uniforms
from softland.scenario import ScenarioConfig
from softland.sim.dynamics import LanderParams
from softland.sim.rotation import dcm_earth_to_body, quat_from_euler

BASE_UNIFORMS = 3 + 3 + 3 + 2  # position, dv_body, euler, (p, q)


class EpisodeStarts(NamedTuple):
    """Where new episodes start, a row per lander."""

    position: np.ndarray  # (n, 3) m
    velocity: np.ndarray  # (n, 3) m/s
    quaternion: np.ndarray  # (n, 4)
    rates: np.ndarray  # (n, 2) p, q rad/s (r starts at 0)
    wind: WindParams


def initial_draws(scenario: ScenarioConfig, rngs: list[np.random.Generator]) -> EpisodeStarts:
    """Initial position, velocity, attitude, rates and wind of a new episode for each generator (Table 1)."""
    n_wind = wind_uniforms(scenario.wind)
    u = np.stack([g.random(BASE_UNIFORMS + n_wind) for g in rngs])
    init = scenario.initial
    lo, hi = np.asarray(init.position_low), np.asarray(init.position_high)
    r0 = lo + (hi - lo) * u[:, 0:3]
    lo, hi = np.asarray(init.dv_body_low), np.asarray(init.dv_body_high)
    dv_b = lo + (hi - lo) * u[:, 3:6]
    tilt = np.deg2rad(init.roll_pitch_deg) * (2.0 * u[:, 6:8] - 1.0)
    yaw = np.deg2rad(init.yaw_deg) * (2.0 * u[:, 8] - 1.0)
    q = quat_from_euler(tilt[:, 0], tilt[:, 1], yaw)
    c_eb = dcm_earth_to_body(q)
    v0 = reference_velocity(r0, scenario.reference) + np.einsum("nji,nj->ni", c_eb, dv_b)
    rates = init.rate * (2.0 * u[:, 9:11] - 1.0)
    return EpisodeStarts(r0, v0, q, rates, wind_from_uniforms(u[:, BASE_UNIFORMS:], scenario.wind))


class LanderDraws:
    """The generators of ``num_envs`` landers and what they draw."""

    def __init__(self, scenario: ScenarioConfig, params: LanderParams, num_envs: int, steps: int):
        self.scenario, self.params, self.num_envs, self.steps = scenario, params, num_envs, steps
        self.campaign = scenario.dispersions if scenario.dispersions.active else None
        self.rngs: list[np.random.Generator] | None = None
        self.dispersion_rngs: list[np.random.Generator] | None = None

    def seed(self, seed: int | None) -> None:
        children = np.random.SeedSequence(seed).spawn(self.num_envs)
        self.rngs = [np.random.default_rng(c) for c in children]
        self.dispersion_rngs = [np.random.default_rng(np.random.SeedSequence(c.entropy, spawn_key=(*c.spawn_key, 1))) for c in children]

    def starts(self, idx: np.ndarray) -> EpisodeStarts:
        """The new episodes of landers ``idx``: their generators move on."""
        return initial_draws(self.scenario, [self.rngs[i] for i in idx])

    def dispersions(self, idx: np.ndarray) -> list[tuple]:
        """The campaign's draws (:func:`softland.env.dispersions.draw`) of landers ``idx`` for their new episodes."""
        return [disp.draw(self.dispersion_rngs[i], self.campaign, self.steps) for i in idx]

    def next_starts(self, idx: np.ndarray) -> list[PlanStart]:
        """Where the next episodes of landers ``idx`` will start, drawn from copies of their generators
        (theirs are left as they are)."""
        if idx.size == 0:
            return []
        first = initial_draws(self.scenario, [copy.deepcopy(self.rngs[i]) for i in idx])
        mass = np.full(idx.size, self.scenario.lander.wet_mass)
        if self.campaign is not None:
            u = np.stack([disp.draw(copy.deepcopy(self.dispersion_rngs[i]), self.campaign, self.steps)[0] for i in idx])
            mass = disp.dispersed(u, self.campaign, self.scenario, self.params).wet_mass
        return [PlanStart(first.position[j], first.velocity[j], float(mass[j])) for j in range(idx.size)]

    def state_dict(self) -> dict:
        return {"rngs": [g.bit_generator.state for g in self.rngs] if self.rngs is not None else None,
                "dispersion_rngs": [g.bit_generator.state for g in self.dispersion_rngs] if self.dispersion_rngs is not None else None}

    def load_state_dict(self, d: dict) -> None:
        for key in ("rngs", "dispersion_rngs"):
            if d.get(key) is not None:
                rngs = [np.random.default_rng() for _ in d[key]]
                for g, st in zip(rngs, d[key]):
                    g.bit_generator.state = st
                setattr(self, key, rngs)
