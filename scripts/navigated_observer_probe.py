#!/usr/bin/env python
"""Issue 34: how much of the observer controller's landing under navigation noise is its truth?

``observer`` reads each lander's true state (softland.control.observer), so navigation noise cannot touch it. Here it
flies the RCS lander on the state its navigation reports instead (softland.control.navigated: rebuilt from the
observation, the position through a constant-gain filter of gain GAIN, 0 for none). The 100 validation landers of
seed 31337, under nothing dispersed, ``nominal.yaml``, it with delay 1, it without navigation noise, and it with
the position noise alone:

    python scripts/navigated_observer_probe.py truth           # the truth, as the observer row flies
    python scripts/navigated_observer_probe.py navigated       # the reported state, filtered
    GAIN=0 VTD=0.7 python scripts/navigated_observer_probe.py navigated

docs/experiments-log.md ("What the observer's truth is worth") has its results.
"""

import dataclasses
import os
import sys

from softland.control.navigated import POSITION_GAIN, Navigated
from softland.control.observer import ObserverController, ObserverGains
from softland.evaluate import run_episodes, summarize_landings
from softland.scenario import NavNoiseConfig, load_dispersions, load_scenario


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
    gain = float(os.environ.get("GAIN", POSITION_GAIN))
    gains = ObserverGains(touchdown_speed=float(os.environ.get("VTD", ObserverGains.touchdown_speed)))
    base = load_scenario("experiments/scenarios/rcs-navigated.yaml")
    flier = (lambda env: ObserverController(env, gains)) if which == "truth" else (lambda env: Navigated(env, ObserverController(env, gains), gain))
    fly_validation(base, flier, validation_campaigns())


if __name__ == "__main__":
    main(sys.argv[1])
