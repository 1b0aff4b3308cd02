"""The robustness table: every row flown under each dispersion of a campaign alone, with a
thruster failing (as the row flies, and handed to the recovery guidance of
:mod:`softland.control.recovery` once the thruster is out), and under everything together;
Monte Carlo with Wilson intervals.

    python -m softland.robustness                       # results/robustness.md and its figure
    python -m softland.robustness --rows baseline sac-tuned --landers 200 --together 1000

Rows: the classical controllers ``baseline`` (the Eq. 31 tracker), ``observer`` (braking guidance and a
disturbance observer), ``observer-rcs`` (the same on the lander of ``experiments/scenarios/rcs.yaml``,
with a yaw RCS) and ``observer-navigated-rcs`` (that flown on its navigation, not the truth), each told of a
failed thruster in every engine-out column, where it recovers, and the committed policies
``results/policies/{row}_seed{k}.pt``, every seed flying the same landers (pooled, as Table 5).
The landers are the Table 5 landers' stream (seed 20211201): its first 100 are Table 5's.
Each cell is kept under ``results/robustness/`` (``ROW__COLUMN__N.json``) beside what it was flown from
(the policy files' SHA-256, the campaign, the landers, the kernel, the recovery gains), so an interrupted
run goes on where it stopped and a cell of anything else is flown again. Which landers each misaligned
column's landers could land at all, as far as their yaw goes, is kept beside it in ``results/robustness/landable/``.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
import time
from pathlib import Path

import numpy as np

from softland.analysis.engine_out import balanced_thrust_range, vertical_landing_possible
from softland.analysis.misalignment import least_touchdown_yaw_rate
from softland.checkpoint import KeyedRecords, sha256_of
from softland.config import EXPERIMENTS_DIR, check, shipped_names, to_dict
from softland.control.recovery import RecoveryGains, recovering
from softland.env.outcome import OUTCOME_NAMES, Outcome
from softland.evaluate import CONTROLLERS, controller_gains, plan_cache, run_episodes
from softland.plotting import row_colours
from softland.scenario import DispersionConfig, EngineOutConfig, ScenarioConfig, load_dispersions, main_engine_inputs, scenario_differences
from softland.sim.dynamics import POS, RATE, VEL
from softland.stats import wilson_interval
from softland.version import __version__

SEED = 20211201  # the Table 5 landers' stream
DEFAULT_ROWS = ("baseline", "observer", "observer-rcs", "observer-navigated-rcs", "sac", "td3", "ddpg", "sac-tuned", "td3-tuned", "ddpg-tuned",
                "sac-precision",
                "td3-precision", "ddpg-precision", "sac-robust", "sac-precision-robust")
ENGINE_OUT = EngineOutConfig(probability=1.0, time=(0.0, 45.0), mode="off")
# rows flown by a controller of softland.evaluate.CONTROLLERS (the row's name less "-rcs") with its gains, on the paper's
# lander (None) or a shipped scenario's: rcs.yaml's has a yaw RCS; rcs-navigated.yaml's also observes what a controller
# flown on its navigation rebuilds the state from
CLASSICAL = {"baseline": None, "observer": None, "observer-rcs": EXPERIMENTS_DIR / "scenarios" / "rcs.yaml",
             "observer-navigated-rcs": EXPERIMENTS_DIR / "scenarios" / "rcs-navigated.yaml"}
TOLD_OF_FAILURES = frozenset(CLASSICAL)  # rows told of a failed thruster in every engine-out column, as a GNC stack is: they recover
HARSH = EXPERIMENTS_DIR / "dispersions" / "harsh.yaml"  # every key of nominal.yaml 1.4-2x
SCALARS = ("wet_mass_pct", "isp_pct", "thrust_bias_pct", "thrust_noise_pct", "misalignment_deg", "com_offset_m", "inertia_pct",
           "delay_steps")


def columns(campaign: DispersionConfig) -> dict[str, DispersionConfig]:
    """nominal, each active key of ``campaign`` alone, engine-out (a thruster off at a uniform time in
    0-45 s; once as the row flies it, once handed to the recovery guidance when the thruster goes
    out), the whole campaign without engine-out, then with one and two more control periods of
    actuation delay, and the shipped harsher campaign :data:`HARSH` whole."""
    check(not campaign.drawn_delay, "delay_steps", f"a robustness campaign flies one delay, got the range {list(campaign.delay_range)}")
    none = DispersionConfig()
    out = {"nominal": none}
    for key in SCALARS:
        if getattr(campaign, key) != getattr(none, key):
            out[key] = dataclasses.replace(none, **{key: getattr(campaign, key)})
    if campaign.nav_noise != none.nav_noise:
        out["nav_noise"] = dataclasses.replace(none, nav_noise=campaign.nav_noise)
    if campaign.wind_scale != none.wind_scale:
        out["wind_scale"] = dataclasses.replace(none, wind_scale=campaign.wind_scale)
    out["engine_out"] = out["engine_out_recovery"] = dataclasses.replace(none, engine_out=ENGINE_OUT)
    out["together"] = dataclasses.replace(campaign, engine_out=EngineOutConfig())
    for k in (1, 2):
        out[f"together_delay_{k}"] = dataclasses.replace(out["together"], delay_steps=campaign.delay_steps + k)
    harsh = load_dispersions(HARSH)
    if harsh != campaign:
        out["harsh"] = dataclasses.replace(harsh, engine_out=EngineOutConfig())
    return out


def row_policies(row: str, policies_dir: Path) -> list:
    """The row's fliers: a classical controller (on the paper's lander, the scenario None, or on its scenario of
    :data:`CLASSICAL`), or its committed policy files, seed by seed."""
    if row in CLASSICAL:
        from softland.scenario import load_scenario

        return [(row, CONTROLLERS[row.removesuffix("-rcs")], CLASSICAL[row] and load_scenario(CLASSICAL[row]))]
    from softland.policy import load_policy

    files = sorted(policies_dir.glob(f"{row}_seed*.pt"))
    if not files:
        raise FileNotFoundError(f"no committed policy for row {row!r} in {policies_dir} (expected {row}_seed<k>.pt)")
    out = []
    for f in files:
        policy = load_policy(f)
        out.append((f.stem, (lambda env, p=policy: p), policy.scenario))
    return out


def landable(results: dict, scenario: ScenarioConfig) -> np.ndarray:
    """Per lander: could it still land from the state its thruster went out in (False where it never did)?
    The envelope of docs/controllability.md with the tilt held within the touchdown attitude limit,
    so the constant-deceleration descent it finds is itself a legal touchdown. A lander hovering or
    climbing when its thruster goes out counts as not landable: the band's floor only brakes."""
    s, failed, lim = results["failure_state"], results["failed_thruster"], scenario.limits
    went_out = ~np.isnan(s[:, 0])
    out = np.zeros(len(failed), dtype=bool)
    for j in np.unique(failed[went_out]):
        rows = np.flatnonzero((failed == j) & went_out)
        band = balanced_thrust_range(scenario.lander, int(j))
        out[rows] = vertical_landing_possible(s[rows, 2], -s[rows, 5], s[rows, 13], band, scenario.world.gravity,
                                              lim.touchdown_attitude_deg, lim.touchdown_speed)
    return out


LANDABLE_VERSION = 1  # of the yaw-landable records


def yaw_torque_possible(dispersions: DispersionConfig) -> bool:
    """Only a misalignment or a centre-of-mass offset gives the radially canted thrusters a yaw torque (Eq. 3)."""
    return dispersions.misalignment_deg > 0.0 or dispersions.com_offset_m > 0.0


def yaw_landable(scenario: ScenarioConfig, landers: int) -> np.ndarray:
    """Per lander of the stream under ``scenario``'s dispersions (ones with :func:`yaw_torque_possible`):
    can it touch down within the rate limit as far as its yaw goes, whatever the controller?
    :func:`softland.analysis.misalignment.least_touchdown_yaw_rate` over flyable flights (a linear
    programme per lander and flight, ~20 s per 1000 landers). A lander with no soft flight at all cannot."""
    from softland.env.vector import VectorLanderEnv

    truth = VectorLanderEnv(landers, scenario).reset(seed=SEED)[1]["truth"]
    d, s, lander = truth.dispersed, truth.state, scenario.lander
    up = 2  # the vertical component of the position, velocity and rate blocks
    rate = least_touchdown_yaw_rate(d.params.force_matrix, d.params.torque_matrix, d.gain * lander.t_min, d.gain * lander.t_max,
                                    d.wet_mass, d.wet_mass * d.params.inertia_per_mass[:, up], s[:, POS][:, up], s[:, VEL][:, up],
                                    s[:, RATE][:, up], scenario.world.gravity, lander.rcs.yaw_torque_nm)
    return rate < scenario.limits.touchdown_rate  # NaN, no soft flight: False


def column_landable(records: KeyedRecords, scenario: ScenarioConfig, landers: int) -> str:
    """:func:`yaw_landable` as a string of 0/1 a lander, from its record where one was made from the same
    lander, initial states, world, limits, dispersions and landers; all landable, with no record, where
    the dispersions give no yaw torque."""
    if not yaw_torque_possible(scenario.dispersions):
        return "1" * landers
    inputs = {"lander": main_engine_inputs(scenario.lander), "initial": to_dict(scenario.initial), "world": to_dict(scenario.world),
              "limits": to_dict(scenario.limits), "dispersions": to_dict(scenario.dispersions), "landers": landers, "seed": SEED}
    if scenario.lander.rcs.enabled:
        inputs["rcs"] = to_dict(scenario.lander.rcs)

    def check(result):
        flags = result["landable"]
        return None if len(flags) == landers and set(flags) <= {"0", "1"} else f"{len(flags)} flags of 0/1 for {landers} landers"

    result = records.load(inputs, check)
    if result is None:
        result = {"landable": "".join("1" if f else "0" for f in yaw_landable(scenario, landers))}
        records.save(inputs, result)
    return result["landable"]


def classical_gains(row: str) -> dict | None:
    """A classical row's gains as data (what its cells are flown with), None for a learned row."""
    return controller_gains(row.removesuffix("-rcs")) if row in CLASSICAL else None


CELL_VERSION = 1  # of the cell records (KeyedRecords): bump when what a cell holds or how it is flown changes


def cell_inputs(row: str, column: str, dispersions: DispersionConfig, landers: int, policies_dir: Path,
                baseline_scenario: ScenarioConfig) -> dict:
    """What a cell is made from: the row's fliers (each policy file's SHA-256, which holds its scenario;
    a classical row's scenario and gains), the column's campaign as data, the landers (count and seed),
    the kernel, and the recovery gains an engine-out cell flies."""
    files = [] if row in CLASSICAL else sorted(policies_dir.glob(f"{row}_seed*.pt"))
    from softland.env.vector import resolve_kernel

    inputs = {"row": row, "column": column, "landers": landers, "seed": SEED, "kernel": resolve_kernel("auto"), "dispersions": to_dict(dispersions),
              "policies": {f.name: sha256_of(f) for f in files},
              "scenario": to_dict(row_policies(row, policies_dir)[0][2] or baseline_scenario) if row in CLASSICAL else None,
              "recovery": to_dict(RecoveryGains()) if dispersions.engine_out.probability > 0 else None}
    if row in CLASSICAL:
        inputs["gains"] = classical_gains(row)
    return inputs


def fly_cell(row: str, column: str, dispersions: DispersionConfig, landers: int, policies_dir: Path, baseline_scenario: ScenarioConfig,
             plan_memo: dict | None = None, recovery: bool = False) -> dict:
    """One cell: every flier of the row on ``landers`` landers under ``dispersions``, pooled.
    ``plan_memo``: the precision task's plans, shared by every cell that flies the same landers.
    ``recovery``: each lander is handed to the guidance of :mod:`softland.control.recovery` once its thruster is out
    (always, for a row :data:`TOLD_OF_FAILURES` flying a failure)."""
    recovery = recovery or (row in TOLD_OF_FAILURES and dispersions.engine_out.probability > 0)
    outcome, fail_time, in_flight, can_land = [], [], [], []
    for _, make_policy, scenario in row_policies(row, policies_dir):
        scenario = dataclasses.replace(scenario or baseline_scenario, dispersions=dispersions)
        if recovery:
            make_policy = recovering(make_policy)
        results = run_episodes(scenario, make_policy, landers, SEED, plan_memo=plan_memo, kernel="auto")
        outcome.append(results["outcome"])
        fail_time.append(results.get("fail_time", np.full(landers, np.nan)))
        if "failure_state" in results:  # a failure drawn after touchdown never happened: no state recorded
            in_flight.append(~np.isnan(results["failure_state"][:, 0]))
            can_land.append(landable(results, scenario))
    outcome = np.concatenate(outcome)
    landed = int((outcome == Outcome.LANDED).sum())
    cell = {"row": row, "column": column, "landers": landers, "fliers": len(fail_time), "episodes": int(outcome.size),
            "success_rate": landed / outcome.size, "success_ci95": list(wilson_interval(landed, outcome.size)),
            "outcomes": {name: int((outcome == o).sum()) for o, name in OUTCOME_NAMES.items()},
            "dispersions": to_dict(dispersions), "kernel": results["kernel"],
            "outcome": "".join(map(str, outcome.tolist()))}  # one Outcome digit per landing
    if dispersions.engine_out.probability > 0:
        cell["fail_time"] = np.round(np.concatenate(fail_time), 2).tolist()
        cell["in_flight"] = "".join("1" if f else "0" for f in np.concatenate(in_flight))  # did the failure happen before touchdown
        cell["landable"] = "".join("1" if f else "0" for f in np.concatenate(can_land))  # and in a state a landing is possible from
        cell["recovery"] = to_dict(RecoveryGains())  # the guidance the baseline, or every flier of a recovery cell, switched to
    return cell


def dominant_failure(cell: dict) -> str:
    fails = {k: v for k, v in cell["outcomes"].items() if k != "landed" and v > 0}
    return max(fails, key=fails.get).replace("_", " ") if fails else "—"


def _flags(cell: dict, key: str = "in_flight") -> np.ndarray:
    """Per landing of an engine-out cell: did its thruster fail before the last control period
    (``landable``: and in a state a landing is still possible from)."""
    return np.array([c == "1" for c in cell[key]], dtype=bool)


def failed_in_flight(cell: dict, key: str = "in_flight") -> dict | None:
    """An engine-out cell restricted to the landers whose thruster failed in flight, in a control
    period before the last (a failure drawn later never happens), or with ``key="landable"`` to those
    of them that could still land; None for a cell without that record."""
    if key not in cell:
        return None
    outcome = np.array([int(o) for o in cell["outcome"]])
    sel = _flags(cell, key)
    landed, n = int((outcome[sel] == Outcome.LANDED).sum()), int(sel.sum())
    return {"episodes": n, "success_rate": landed / max(n, 1), "success_ci95": list(wilson_interval(landed, n)) if n else [0.0, 1.0],
            "outcomes": {name: int((outcome[sel] == o).sum()) for o, name in OUTCOME_NAMES.items()}}


# the engine-out cells' landings counted again on a subset: column -> (cell column, subset)
SUBSETS = {"engine_out_in_flight": ("engine_out", "in_flight"), "engine_out_landable": ("engine_out", "landable"),
           "recovery_in_flight": ("engine_out_recovery", "in_flight"), "recovery_landable": ("engine_out_recovery", "landable")}


def of_landable(cell: dict, landable: str) -> str:
    """'X% of K landable': the cell's landings among the landers ``landable`` (one 0/1 a lander) marks,
    every flier of the row flying the same landers; '' where every lander is landable."""
    flags = np.array([c == "1" for c in landable], dtype=bool)
    if flags.all():
        return ""
    landed = np.array([int(o) for o in cell["outcome"]]).reshape(-1, flags.size) == Outcome.LANDED
    return f"<br>{100 * landed[:, flags].mean():.1f}% of {int(flags.sum())} landable" if flags.any() else "<br>none landable"


def format_table(cells: dict, rows: list[str], cols: list[str], landable: dict | None = None) -> list[str]:
    """The markdown table; after ``engine_out``, the same landers counted only where the failure came in
    flight, and only where it came in a state a landing is possible from; ``engine_out_recovery`` by those two subsets.
    ``landable``: (row, column) -> :func:`column_landable`, each such cell's landings counted again among its landable landers."""
    landable = landable or {}
    expand = {"engine_out": ["engine_out", "engine_out_in_flight", "engine_out_landable"],
              "engine_out_recovery": ["recovery_in_flight", "recovery_landable"]}
    cols = [x for c in cols for x in expand.get(c, [c])]
    head = "| row | " + " | ".join(c.replace("_", " ") for c in cols) + " |"
    lines = [head, "|---|" + "---:|" * len(cols)]
    for r in rows:
        out = []
        for c in cols:
            cell = cells.get((r, c))
            if c in SUBSETS:
                source, key = SUBSETS[c]
                cell = failed_in_flight(cells[(r, source)], key) if (r, source) in cells else None
                if cell is not None:
                    (lo, hi), n = cell["success_ci95"], cell["episodes"]
                    out.append(f"{100 * cell['success_rate']:.1f}% [{100 * lo:.1f}, {100 * hi:.1f}] of {n}<br>{dominant_failure(cell)}")
                    continue
            if cell is None:
                out.append("not run")
                continue
            lo, hi = cell["success_ci95"]
            share = of_landable(cell, landable[(r, c)]) if (r, c) in landable else ""
            out.append(f"{100 * cell['success_rate']:.1f}% [{100 * lo:.1f}, {100 * hi:.1f}]{share}<br>{dominant_failure(cell)}")
        lines.append(f"| {r} | " + " | ".join(out) + " |")
    return lines


def engine_out_figure(cells: dict, rows: list[str], out: Path) -> Path | None:
    """Success against the failure time, 5 s bins, one line per row; failures in flight only. Left
    as the rows fly, right handed to the recovery guidance once the thruster is out. Rows whose
    curves are the same in both (the classical rows all recover alike) share one line and one label."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    columns = ("engine_out", "engine_out_recovery")
    edges = np.arange(0.0, 50.0, 5.0)
    curves: dict[tuple, list[str]] = {}  # the row's (centres, rates) in each column -> the rows that drew it
    for r in rows:
        curve = []
        for column in columns:
            cell = cells.get((r, column))
            if cell is None:
                curve.append(None)
                continue
            t, landed = np.asarray(cell["fail_time"]), np.array([int(o) for o in cell["outcome"]]) == Outcome.LANDED
            if "in_flight" in cell:  # only the failures that came in flight
                flying = _flags(cell)
                t, landed = t[flying], landed[flying]
            bins = [(0.5 * (lo + hi), 100 * landed[(t >= lo) & (t < hi)].mean()) for lo, hi in zip(edges[:-1], edges[1:])
                    if ((t >= lo) & (t < hi)).any()]
            curve.append(tuple(bins))
        if any(c is not None for c in curve):
            curves.setdefault(tuple(curve), []).append(r)
    if not curves:
        return None
    fig, axes = plt.subplots(1, 2, figsize=(12.5, 4.2), sharey=True)
    colours = row_colours(rows)
    for curve, same in curves.items():
        for ax, bins in zip(axes, curve):
            if bins:
                ax.plot([c for c, _ in bins], [v for _, v in bins], marker="o", label="\n= ".join(same), color=colours[same[0]])
    for ax, title in zip(axes, ("as the row flies", "handed to the recovery guidance")):
        ax.set_xlabel("time of the thruster failure (s)")
        ax.set_title(f"One thruster off, failures in flight: {title}", fontsize=10)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("landed (%)")
    axes[0].set_ylim(-2, 102)
    fig.tight_layout(rect=(0.0, 0.0, 0.88, 1.0))
    fig.legend(*axes[0].get_legend_handles_labels(), loc="center right", fontsize=8)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def main(argv: list[str] | None = None) -> int:
    ap = _parser()
    args = ap.parse_args(argv)
    try:
        campaign = load_dispersions(args.campaign)
        policies_dir = args.results / "policies"
        for r in args.rows:  # every row's files before any flight
            if r not in CLASSICAL and not sorted(policies_dir.glob(f"{r}_seed*.pt")):
                raise FileNotFoundError(f"no committed policy for row {r!r} in {policies_dir} (expected {r}_seed<k>.pt)")
        if not (1 <= args.landers <= 10**6 and 1 <= args.together <= 10**6):
            raise ValueError(f"--landers and --together must be in [1, 1000000], got {args.landers} and {args.together}")
    except (ValueError, OSError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    cols = columns(campaign)
    cells = _fly_cells(args, cols, policies_dir)
    md = _write_markdown(args, cells, cols, _landable(args, cols, policies_dir))
    print(f"wrote {md}")
    return 0


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="python -m softland.robustness", description=" ".join(__doc__.split("\n\n")[0].split()).replace(":mod:", ""))
    ap.add_argument("--version", action="version", version=f"%(prog)s (softland) {__version__}")
    ap.add_argument("--campaign", type=str, default=EXPERIMENTS_DIR / "dispersions" / "nominal.yaml",
                    help="the dispersion campaign: a file or a shipped name (" + ", ".join(shipped_names("campaign")) + "; default nominal)")
    ap.add_argument("--rows", nargs="+", default=list(DEFAULT_ROWS))
    ap.add_argument("--landers", type=int, default=1000, help="landers per cell and flier (default 1000)")
    ap.add_argument("--together", type=int, default=10000, help="landers for 'everything together' (default 10000)")
    ap.add_argument("--results", type=Path, default=Path("results"),
                    help="the results directory: the rows' policies/, and where robustness.md, its figure and the cell cache go")
    return ap


def _fly_cells(args: argparse.Namespace, cols: dict, policies_dir: Path) -> dict:
    """Every (row, column) cell: from its record where one was made from the same inputs, else flown and recorded."""
    from softland.scenario import load_scenario

    baseline_scenario = load_scenario()
    records = KeyedRecords(args.results / "robustness", "robustness-cell", CELL_VERSION, scenario_differences)
    cells = {}
    plan_memo = plan_cache()  # the precision rows' plans: one solve per lander and initial mass, kept on disk
    for r in args.rows:
        for c, d in cols.items():
            n = args.together if c == "together" else args.landers
            inputs, name = cell_inputs(r, c, d, n, policies_dir, baseline_scenario), f"{r}__{c}__{n}"
            cell = records.load(inputs, name=name)
            if cell is not None:
                cells[(r, c)] = cell
                continue
            t0 = time.perf_counter()
            cells[(r, c)] = cell = fly_cell(r, c, d, n, policies_dir, baseline_scenario, plan_memo, recovery=c == "engine_out_recovery")
            records.save(inputs, cell, name=name)
            print(f"{r:14s} {c:18s} {100 * cell['success_rate']:5.1f}% of {cell['episodes']} ({time.perf_counter() - t0:.0f} s)", flush=True)
    return cells


def _landable(args: argparse.Namespace, cols: dict, policies_dir: Path) -> dict:
    """(row, column) -> :func:`column_landable` of the row's scenario under the column's dispersions, for
    every column but engine-out's (those cells count their own landable failures)."""
    from softland.scenario import load_scenario

    baseline_scenario, records = load_scenario(), KeyedRecords(args.results / "robustness" / "landable", "yaw-landable", LANDABLE_VERSION)
    out = {}
    for r in args.rows:
        scenario = row_policies(r, policies_dir)[0][2] or baseline_scenario
        for c, d in cols.items():
            if d.engine_out.probability == 0.0:
                n = args.together if c == "together" else args.landers
                out[(r, c)] = column_landable(records, dataclasses.replace(scenario, dispersions=d), n)
    return out


def _write_markdown(args: argparse.Namespace, cells: dict, cols: dict, landable: dict) -> Path:
    """robustness.md and its engine-out figure, from the cells."""
    md = args.results / "robustness.md"
    fig = engine_out_figure(cells, args.rows, args.results / "robustness_engine_out.png")
    shown = os.path.relpath(args.campaign) if not os.path.relpath(args.campaign).startswith("..") else args.campaign
    lines = ["# Robustness: success under dispersions", "",
             f"`python -m softland.robustness` with the campaign `{shown}`. Each cell: the share of soft landings (Eq. 30) with "
             f"its 95% Wilson interval, and the most frequent failure below it. Every flier of a row (its committed seeds, pooled) "
             f"flies the same {args.landers} landers of the Table 5 stream (seed {SEED}; its first 100 are Table 5's), "
             f"{args.together} for 'together'. The rows: the classical controllers baseline (the Eq. 31 tracker), observer "
             "(braking guidance with disturbance and acceleration observers, softland.control.observer) and observer-rcs (the same on the "
             "lander of experiments/scenarios/rcs.yaml, with a 400 N m yaw RCS) read the true state; observer-navigated-rcs is "
             "observer-rcs flown on the state its navigation reports instead (softland.control.navigated: rebuilt from the "
             "observation of experiments/scenarios/rcs-navigated.yaml, the position filtered), the same information a learned "
             "policy has. Then the committed learned policies; every row but the two -rcs ones flies the paper's lander, which has "
             "no yaw authority. The columns:", "",
             "- *nominal*, then each dispersion of the campaign alone (docs/paper-notes.md, 'Dispersions', defines each key);",
             "- *engine out*: one thruster, uniform, off at a time uniform in 0-45 s. The classical rows are "
             "told which and when, and recover;",
             "- *engine out in flight*: the same landers, counted only where the thruster failed in flight, in a control period "
             "before the last. A failure drawn later never happens, so fast fliers meet fewer. The figure counts only these;",
             "- *engine out landable*: counted only where the thruster failed in a state a landing is still possible from: a "
             "constant deceleration inside the five thrusters' balanced band, the thrust tilted at most the touchdown attitude "
             "limit, reaches the ground below the touchdown speed (docs/controllability.md);",
             "- *recovery in flight* and *recovery landable*: the same failures, with each row's lander handed, once its thruster "
             "is out, to the recovery guidance of softland.control.recovery. It is told which thruster and when, as the classical "
             "rows are in every engine-out column: a classical contingency mode, not the policy's own flying;",
             "- *together*: the whole campaign, engine-out excluded;",
             "- *together delay 1* and *together delay 2*: the same with one and two more control periods (0.2 s each) of "
             "actuation delay;",
             "- *harsh*: the campaign experiments/dispersions/harsh.yaml whole (every key 1.4-2x nominal's), engine-out excluded.", "",
             "Where some landers cannot touch down within the rate limit whatever the controller, a second line counts the "
             "cell's landings among the landers that can: a misalignment or a centre-of-mass offset gives the canted thrusters "
             "a yaw torque they cannot always cancel, and over the shortest flight a lander can fly (coasting at T_min, then "
             "braking at T_max) or any longer one, the yaw rate it leaves may stay above 0.2 rad/s "
             "(softland.analysis.misalignment). The analysis counts fewer unlandable landers than stricter models do, so some "
             "landers it counts landable cannot land either, and these shares are if anything low (docs/controllability.md).", ""]
    lines += format_table(cells, args.rows, list(cols), landable)
    if fig is not None:
        lines += ["", f"![success against the failure time]({fig.name})"]
    md.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return md


if __name__ == "__main__":
    try:
        sys.exit(main())
    except KeyboardInterrupt:
        print("interrupted: the cells flown so far are kept; the same command goes on", file=sys.stderr)
        sys.exit(130)
