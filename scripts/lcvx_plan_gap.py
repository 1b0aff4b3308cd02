#!/usr/bin/env python
"""Issue 34, item 3: how far above the fuel bound the lcvx controller's plan is before it is flown,
setting by setting, on validation landers (SeedSequence 31337, never Table 5's).

    python scripts/lcvx_plan_gap.py 40     (docs/experiments-log.md, "Where the lcvx fuel gap comes from")
"""

import dataclasses
import sys

import numpy as np

from softland.control.lcvx import LcvxSettings
from softland.env.vector import VectorLanderEnv
from softland.optimal import flight_plan_problem, fuel_bound_problem
from softland.scenario import load_scenario
from softland.sim.dynamics import MASS, POS, VEL

n = int(sys.argv[1]) if len(sys.argv) > 1 else 40
scenario = load_scenario()
env = VectorLanderEnv(n, scenario, kernel="numpy")
env.reset(seed=31337)
s = env.state.copy()
lcvx = LcvxSettings().plan
crash = scenario.limits.crash_attitude_deg
variants = {
    "the lcvx plan (thrust margins 12%/12%, 15 deg, upright over 2 s, 1.0 m/s)": lcvx,
    "no thrust margins": dataclasses.replace(lcvx, thrust_margin=(0.0, 0.0)),
    "no margins, tilt to the crash limit": dataclasses.replace(lcvx, thrust_margin=(0.0, 0.0), max_tilt_deg=crash),
    "no margins, crash tilt, no upright end": dataclasses.replace(lcvx, thrust_margin=(0.0, 0.0), max_tilt_deg=crash, upright_s=0.0),
    "margins only (crash tilt, no upright end)": dataclasses.replace(lcvx, max_tilt_deg=crash, upright_s=0.0),
    **{f"thrust margins {m}": dataclasses.replace(lcvx, thrust_margin=m) for m in [(0.0, 0.12), (0.12, 0.0), (0.05, 0.12), (0.06, 0.06)]},
    **{f"touchdown {v} m/s": dataclasses.replace(lcvx, touchdown_speed=v) for v in (1.3, 1.5)},
}
bound = fuel_bound_problem(scenario)
b = np.array([bound.solve_free_time(s[i, POS], s[i, VEL], s[i, MASS]).fuel for i in range(n)])
print(f"fuel bound: median {np.median(b):.2f} kg over {n} landers")
for name, settings in variants.items():
    problem = flight_plan_problem(scenario, settings)
    plans = [problem.solve_free_time(s[i, POS], s[i, VEL], s[i, MASS]) for i in range(n)]
    ratio = np.array([np.nan if p is None else p.fuel for p in plans]) / b
    print(f"{name}: plan / bound median {np.nanmedian(ratio):.3f}, p95 {np.nanpercentile(ratio, 95):.3f}, "
          f"infeasible {int(np.isnan(ratio).sum())}", flush=True)
