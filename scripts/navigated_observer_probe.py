#!/usr/bin/env python
"""Issue 34: how much of the observer controller's landing under navigation noise is its truth?

``observer`` reads each lander's true state (softland.control.observer), so navigation noise cannot touch it. Here it
flies the RCS lander on the state its navigation reports instead, rebuilt exactly from the observation (position,
attitude, rates and the fuel fraction are in it; the velocity is C_e^b' dv_b + v_ref(r), Eq. 38), optionally through a
constant-gain position filter (GAIN: r <- r + v dt, then r <- r + GAIN (r_nav - r)). The 100 validation landers of
seed 31337, under nothing dispersed, ``nominal.yaml``, it with delay 1, it without navigation noise, and it with
the position noise alone:

    python scripts/navigated_observer_probe.py truth           # the truth, as the observer row flies
    python scripts/navigated_observer_probe.py navigated       # the reported state
    GAIN=0.1 python scripts/navigated_observer_probe.py navigated

A probe, not a library feature: docs/experiments-log.md ("What the observer's truth is worth") has its results.
"""

import dataclasses
import os
import sys

import numpy as np

from softland.control.observer import ObserverController, ObserverGains
from softland.control.privileged import Privileged
from softland.env.observation import OBS_DIM
from softland.env.reference import reference_velocity
from softland.evaluate import run_episodes, summarize_landings
from softland.scenario import NavNoiseConfig, load_dispersions, load_scenario
from softland.sim.dynamics import MASS, POS, QUAT, RATE, VEL
from softland.sim.rotation import dcm_earth_to_body


class NavigatedObserver(Privileged):
    """The observer controller handed the state the navigation reports (from ``obs``) in place of the truth's."""

    def __init__(self, env, gain: float, gains: ObserverGains):
        self.inner, self.scenario, self.gain, self.filtered = ObserverController(env, gains), env.scenario, gain, None

    @property
    def sent(self):
        """The commands sent, which a flier that perturbs them writes into (as it does the observer's)."""
        return self.inner.sent

    def __call__(self, obs, truth):
        sc, lander = self.scenario, self.scenario.lander
        s = np.empty_like(truth.state)
        s[:, POS] = obs[:, OBS_DIM : OBS_DIM + 3] * sc.observation.position_scale
        s[:, QUAT], s[:, RATE] = obs[:, 12:16], obs[:, 9:12]
        s[:, MASS] = obs[:, OBS_DIM + 3] * lander.fuel_mass + lander.dry_mass  # the nominal dry mass: a drawn one is not known
        s[:, VEL] = np.einsum("nji,nj->ni", dcm_earth_to_body(s[:, QUAT]), obs[:, 0:3]) + reference_velocity(s[:, POS], sc.reference)
        if self.scenario.dispersions.nav_noise == NavNoiseConfig():  # the rebuilt state is the truth, to float32 rounding
            gap = np.abs(s - truth.state)[:, : MASS + int(not self.scenario.dispersions.active)].max()  # a drawn wet mass is not observed
            assert gap < 1e-3, f"the state rebuilt from the observation is {gap} off the truth"
        if self.gain:
            if self.filtered is None:
                self.filtered, self.velocity = s[:, POS].copy(), s[:, VEL].copy()
            self.filtered += 0.5 * (self.velocity + s[:, VEL]) * sc.sim.dt
            self.filtered += self.gain * (s[:, POS] - self.filtered)
            start = truth.episode_start
            self.filtered[start], self.velocity = s[start][:, POS], s[:, VEL].copy()
            s[:, POS] = self.filtered
        return self.inner(obs, truth._replace(state=s))


def validation_campaigns() -> tuple:
    """(name, campaign or None) of the probes' columns: nothing dispersed, ``nominal.yaml``, it with delay 1, it
    without navigation noise, and it with the position noise alone."""
    campaign = load_dispersions("experiments/dispersions/nominal.yaml")
    position_alone = NavNoiseConfig(position_m=campaign.nav_noise.position_m)
    return (("nothing dispersed", None), ("together", campaign), ("together, delay 1", dataclasses.replace(campaign, delay_steps=1)),
            ("together, no navigation noise", dataclasses.replace(campaign, nav_noise=NavNoiseConfig())),
            ("together, position noise alone", dataclasses.replace(campaign, nav_noise=position_alone)))


def fly_validation(base, make_policy, cases) -> None:
    """Print the landings of ``make_policy`` on the 100 validation landers of seed 31337 of ``base`` under each case."""
    for name, dispersed in cases:
        sc = base if dispersed is None else dataclasses.replace(base, dispersions=dispersed)
        outcomes = summarize_landings(run_episodes(sc, make_policy, 100, 31337))["outcomes"]
        print(f"{name}: landed {outcomes['landed']}/100 {outcomes}", flush=True)


def main(which: str) -> None:
    gain = float(os.environ.get("GAIN", "0"))
    gains = ObserverGains(touchdown_speed=float(os.environ.get("VTD", ObserverGains.touchdown_speed)))
    base = load_scenario("experiments/scenarios/rcs.yaml")
    base = dataclasses.replace(base, observation=dataclasses.replace(base.observation, position=True, mass=True))
    flier = (lambda env: ObserverController(env, gains)) if which == "truth" else (lambda env: NavigatedObserver(env, gain, gains))
    fly_validation(base, flier, validation_campaigns())


if __name__ == "__main__":
    main(sys.argv[1])
