#!/usr/bin/env python
"""Issue 34, item 3: the lcvx controller flown with variants of its settings on validation landers
(SeedSequence 31337, never Table 5's): landed, and fuel over each lander's bound.

    python scripts/lcvx_fly.py 40 '[{}, {"plan": {"thrust_margin": [0.03, 0.12]}}]'

Each variant is {"plan": {PlanSettings keys}, "controller": {other LcvxSettings keys}}.
"""

import dataclasses
import json
import sys
import time

import numpy as np

from softland.control.lcvx import LcvxController, LcvxSettings
from softland.env.outcome import OUTCOME_NAMES, Outcome
from softland.evaluate import fuel_bounds, run_episodes
from softland.scenario import load_scenario

n, variants = int(sys.argv[1]), json.loads(sys.argv[2])
scenario = load_scenario()
bound = fuel_bounds(scenario, n, 31337)
base = LcvxSettings()
for variant in variants:
    plan = dataclasses.replace(base.plan, **{k: tuple(v) if isinstance(v, list) else v for k, v in variant.get("plan", {}).items()})
    settings = dataclasses.replace(base, plan=plan, **variant.get("controller", {}))
    start = time.time()
    flights = run_episodes(scenario, lambda env: LcvxController(env, settings), n, 31337)
    landed = flights["outcome"] == Outcome.LANDED
    ratio = flights["fuel_used"] / bound
    outcomes = {name: int((flights["outcome"] == o).sum()) for o, name in OUTCOME_NAMES.items()}
    print(f"{json.dumps(variant)}: landed {int(landed.sum())}/{n}, fuel / bound median {np.median(ratio):.3f} "
          f"(p95 {np.percentile(ratio, 95):.3f}), {outcomes} ({time.time() - start:.0f} s)", flush=True)
