"""``results/report.md`` and its figures, generated from a study's trial results (never by hand)."""

from __future__ import annotations

import csv
import hashlib
import io
import json
import sys
from pathlib import Path
from typing import NamedTuple

import numpy as np

from softland import optimal, plotting
from softland.checkpoint import write_bytes_atomic, write_json
from softland.config import from_dict, to_dict
from softland.env import draws, kernel, observation, vector
from softland.env import outcome as ending
from softland.env.outcome import OUTCOME_NAMES, Outcome
from softland.plotting import row_colours
from softland.scenario import DispersionConfig, load_scenario

PAPER_SUCCESS = {"ddpg": 0.74, "td3": 0.92, "sac": 0.96}  # Table 5
FIG7_LANDERS = 30  # trajectories drawn in Fig. 7, and kept in a trial record
PAPER_TABLES = {  # Tables 2-4: (config path, paper value)
    "ddpg": {"sigma": ("agent.exploration_noise", 0.02), "D": ("train.buffer_size", 1e6), "rho": ("agent.polyak", 0.998),
             "policy learning rate": ("agent.actor_lr", 1e-3), "value learning rate": ("agent.critic_lr", 5e-4)},
    "td3": {"sigma1": ("agent.exploration_noise", 0.02), "sigma2": ("agent.policy_noise", 0.02), "c": ("agent.noise_clip", 0.02),
            "D": ("train.buffer_size", 1e6), "rho": ("agent.polyak", 0.995),
            "policy learning rate": ("agent.actor_lr", 1e-3), "value learning rate": ("agent.critic_lr", 1e-3)},
    "sac": {"D": ("train.buffer_size", 1e6), "rho": ("agent.polyak", 0.995), "alpha": ("agent.alpha", 0.05),
            "policy learning rate": ("agent.actor_lr", 1e-3), "value learning rate": ("agent.critic_lr", 1e-3)},
}
UNSTATED = ["agent.hidden", "agent.gamma", "agent.batch_size", "train.warmup_steps", "train.updates_per_step", "train.total_steps", "train.num_envs"]


def _get(cfg: dict, dotted: str):
    for part in dotted.split("."):
        cfg = cfg.get(part) if isinstance(cfg, dict) else None
    return cfg


def _names(specs) -> str:
    return ", ".join(f"{s.name} seed {s.seed}" for s in specs)


def _wall_clock(minutes: list[float]) -> str:
    """The rows' training wall-clock: the mean, then each seed's where there are several."""
    if not minutes:
        return "–"
    each = f"; {', '.join(_fmt(m) for m in minutes)}" if len(minutes) > 1 else ""
    return f"{_fmt(float(np.mean(minutes)))}{each}"


def _fmt(x, spec=".3g") -> str:
    if isinstance(x, (list, tuple)):
        return "×".join(str(v) for v in x)
    return "–" if x is None else format(x, spec)


def _tables_2_4(groups: dict) -> list[str]:
    lines = []
    for name, rows in groups.items():
        algo = rows[0].algo
        if algo is None:
            continue
        table = {"ddpg": "Table 2", "td3": "Table 3", "sac": "Table 4"}[algo] + ("" if name == algo else " (deviation)")
        lines += [f"### {table}: {name} ({algo.upper()})", "", "| parameter | config key | used | paper |", "|---|---|---|---|"]
        cfg = rows[0].config
        for label, (key, paper) in PAPER_TABLES[algo].items():
            lines.append(f"| {label} | `{key}` | {_fmt(_get(cfg, key), 'g')} | {paper:g} |")
        for key in UNSTATED:
            lines.append(f"| (unstated) | `{key}` | {_fmt(_get(cfg, key), 'g')} | – |")
        lines.append("")
    return lines


def _load(record: Path) -> dict:
    return dict(np.load(record / "eval_trajectories.npz"))


def _fuel_and_precision(groups: dict, data: dict, study, out: Path) -> tuple[list[str], dict]:
    """The "Fuel and precision" table: every row's landings against each lander's convex fuel
    optimum; (report lines, {row: bounds of its landers})."""
    from softland.config import from_dict
    from softland.evaluate import fuel_bounds, summarize_landings
    from softland.scenario import ScenarioConfig

    lines = ["## Fuel and precision", "",
             "Each Table 5 lander's propellant against its own convex fuel optimum (`softland.optimal`: 3-DOF, lossless "
             "convexification, the thrust within the crash tilt, arrival at the target under v_lim), solved once and "
             "cached in `bounds/`. Fuel ratios are over soft landings, errors and speeds over touchdowns (landed or hard).", "",
             "| trial | success | landing error m (median, p95) | touchdown speed m/s (median, p95) | fuel kg (median) "
             "| fuel / bound (median, p95) | flight s (median) |", "|---|---|---|---|---|---|---|"]
    bounds = {}
    for name, rows in groups.items():
        try:
            bound = fuel_bounds(from_dict(ScenarioConfig, rows[0].scenario), study.eval_episodes, study.eval_seed, out / "bounds")
        except ImportError:
            return ["## Fuel and precision", "", "Not drawn: the fuel bounds need the optimal extra (cvxpy, clarabel).", ""], {}
        bounds[name] = bound
        pooled = pooled_landings(data[name])
        pooled["fuel_bound"] = np.concatenate([bound] * len(rows))
        rep = summarize_landings(pooled)
        err, spd, ratio = rep["landing_error_m"], rep["touchdown_speed_mps"], rep["fuel_ratio"]
        lines.append(f"| {name} | {rep['success_rate']:.1%} | {_fmt(err['median'])}, {_fmt(err['p95'])} | {_fmt(spd['median'])}, "
                     f"{_fmt(spd['p95'])} | {_fmt(rep['fuel_used_kg']['median'])} | {_fmt(ratio['median'])}, {_fmt(ratio['p95'])} "
                     f"| {_fmt(rep['flight_time_s']['median'])} |")
    if not bounds:
        return [], {}
    lines += ["", f"Median fuel bound of the {study.eval_episodes} landers: {_fmt(float(np.nanmedian(bound)))} kg.", ""]
    return lines, bounds


def budget_rows(groups: dict) -> list[str]:
    """The learning rows trained at the paper's own budget (``experiments/{algo}-budget.yaml``: named so)."""
    return [n for n, rows in groups.items() if rows[0].config and n.endswith("-budget")]


STALL_EPISODES = 500  # the training episodes that show where a budget row's training stands at its end


def _budget_stall(groups: dict, records: Path) -> list[str]:
    """Where the budget rows' training stands at the paper's budget: how each seed's last training
    episodes ended and what each ending paid on the paper's reward, beside the paper's Fig. 5 level."""
    rows = []
    for name in budget_rows(groups):
        for r in groups[name]:
            log = _episode_log(records / f"{name}-seed{r.seed}")
            if log is None:
                continue
            outcome, paid = log.outcome[-STALL_EPISODES:], log.ret[-STALL_EPISODES:]
            counts = "/".join(str(int((outcome == code).sum())) for code in OUTCOME_NAMES)
            means = [_fmt(float(paid[outcome == code].mean())) if (outcome == code).any() else "–"
                     for code in (Outcome.LANDED, Outcome.HARD_LANDING, Outcome.TIMEOUT)]
            rows.append(f"| {name} | {r.seed} | {log.step.size} | {outcome.size} | {counts} | {_fmt(float(paid.mean()))} | "
                        f"{' | '.join(means)} | {PAPER_FIG5[r.algo][1]:g} |")
    if not rows:
        return []
    return ["## The budget rows: where training stands at the paper's budget", "",
            f"How each seed's last {STALL_EPISODES} training episodes ended (land/hard/attitude/fuel/timeout), their mean "
            "reward, and the mean reward of those that landed, landed hard and ran to T_f (timeout: the lander hovers), "
            "beside the level the paper's Fig. 5 text gives. Hovering to T_f pays a large part of what a landing pays: "
            "the constant κ of Eq. (35) is paid for every step flown (the reward's weights are softland's where the paper "
            "prints none, docs/paper-notes.md).", "",
            "| trial | seed | episodes | last | outcomes (land/hard/attitude/fuel/timeout) | mean reward | landed | hard | timeout "
            "| paper's Fig. 5 |", "|---|---|---|---|---|---|---|---|---|---|", *rows, ""]


def pooled_landings(arrays: list[dict]) -> dict:
    """The landings of several records as one :func:`~softland.evaluate.run_episodes` result."""
    keys = ("outcome", "landing_error", "touchdown_speed", "fuel_used", "flight_time", "episode_return")
    return {k: np.concatenate([a[k] for a in arrays]) for k in keys}


def write_report(study, base: Path, results: list, missing: list = ()) -> Path:
    """Write report.md, table5.json and the PNG figures under the study's results_dir, from its trial records."""
    out = (base / study.results_dir).resolve()
    records = out / "trials"
    groups: dict[str, list] = {}
    for r in results:
        groups.setdefault(r.name, []).append(r)
    data = {name: [_load(records / f"{r.name}-seed{r.seed}") for r in rows] for name, rows in groups.items()}

    lines = [
        f"# softland study `{study.name}`: reproduction of Tables 2–5 and Figures 5–8",
        "",
        "Generated by `python -m softland.experiments` from the committed code; do not edit by hand.",
        f"Study seeds {list(study.seeds)} (each row names the seeds it pools); Table 5 evaluates {study.eval_episodes} landings "
        f"per policy on landers seeded by `SeedSequence({study.eval_seed})`, disjoint from the training seeds.",
        "",
        "## Table 5: landing success",
        "",
        *([f"Not run yet (no result): {_names(missing)}.", ""] if missing else []),
        "| trial | seeds | paper | success (mean ± std over seeds) | pooled | 95% Wilson | outcomes (land/hard/attitude/fuel/timeout) "
        "| landing error m (median, p95) | touchdown speed m/s (median, p95) | fuel kg (median) | flight s (median) "
        "| env steps | train wall-clock min (mean; each seed) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    lines += [_table5_row(name, rows, data[name]) for name, rows in groups.items()]
    lines += ["", "Landing error and touchdown speed are over touchdowns (landed or hard); fuel and flight time over all episodes.", ""]
    fuel_lines, bounds = _fuel_and_precision(groups, data, study, out)
    lines += fuel_lines
    lines += _budget_stall(groups, records)
    lines += ["## Trials", "", "| trial | config | overrides (deviations from it) |", "|---|---|---|"]
    for t in study.trials:
        what = f"controller `{t.controller}`" if t.controller else f"`{t.config}`"
        lines.append(f"| {t.name} | {what} | {', '.join(f'`{o}`' for o in t.overrides) or '–'} |")
    lines.append("")
    lines += ["## Tables 2–4: hyper-parameters used", ""] + _tables_2_4(groups)

    figs = _figures(groups, data, records, out, bounds, study)
    for title, fname, note in figs:
        lines += [f"## {title}", "", f"![{title}]({fname})", "", *([note, ""] if note else [])]
    if (out / "robustness.md").exists():
        lines += ["## Robustness", "", "Every committed row under the dispersions, engine failures and sensor noise of "
                  "`experiments/dispersions/nominal.yaml`, and the baseline: [robustness.md](robustness.md) "
                  "(`python -m softland.robustness`).", ""]
    lines += ["## Re-measure", "", "```", "python -m softland.experiments experiments/paper.yaml   # skips finished trials",
              "python -m softland.evaluate --policy results/policies/sac_seed0.pt --episodes 100 --seed "
              f"{study.eval_seed}", "```", ""]
    path = out / "report.md"
    write_bytes_atomic(path, ["\n".join(lines).encode()])
    _write_table5_json(study, results, out)
    return path


def _table5_row(name: str, rows: list, arrays: list[dict]) -> str:
    """One trial's row of Table 5: its seeds' success rates, and their landings pooled."""
    from softland.evaluate import summarize_landings

    rates = [r.table5["success_rate"] for r in rows]
    pooled = summarize_landings(pooled_landings(arrays))  # the same summary as every evaluation
    landed, n = pooled["outcomes"]["landed"], pooled["episodes"]
    lo, hi = pooled["success_ci95"]
    err, spd = pooled["landing_error_m"], pooled["touchdown_speed_mps"]
    fuel, flight = pooled["fuel_used_kg"], pooled["flight_time_s"]
    counts = "/".join(str(c) for c in pooled["outcomes"].values())
    algo, task = rows[0].algo, rows[0].scenario or {}
    paper_task = (task.get("reference", {}).get("mode", "guidance") == "guidance"
                  and not from_dict(DispersionConfig, task.get("dispersions", {})).active)
    paper = f"{PAPER_SUCCESS[algo]:.0%}" if algo in PAPER_SUCCESS and paper_task else "–"  # the paper's figure is of its own task
    steps = [r.train.env_steps for r in rows if r.train]
    wall = [r.train.wall_s / 60 for r in rows if r.train]
    std = f" ± {np.std(rates):.1%}" if len(rates) > 1 else ""
    seeds = ", ".join(str(r.seed) for r in rows)
    return (
        f"| {name} | {seeds} | {paper} | {np.mean(rates):.1%}{std} | {landed}/{n} | [{lo:.1%}, {hi:.1%}] | {counts} "
        f"| {_fmt(err['median'])}, {_fmt(err['p95'])} | {_fmt(spd['median'])}, {_fmt(spd['p95'])} | {_fmt(fuel['median'])} "
        f"| {_fmt(flight['median'])} | {int(np.mean(steps)) if steps else '–'} | {_wall_clock(wall)} |"
    )


def _write_table5_json(study, results: list[dict], out: Path) -> None:
    """Per-policy Table 5 counts, so a test can re-evaluate the committed policies against them."""
    rows = {}
    for r in results:
        key = f"{r.name}_seed{r.seed}"
        rows[key] = {
            "policy": f"policies/{key}.pt" if r.config else None,
            "episodes": r.table5["episodes"],
            "eval_seed": study.eval_seed,
            "outcomes": r.table5["outcomes"],
            "success_rate": r.table5["success_rate"],
        }
    write_json(out / "table5.json", rows)


class EpisodeLog(NamedTuple):
    """A training log's episodes in training order."""

    step: np.ndarray  # the env step at each episode's end
    ret: np.ndarray  # its return
    outcome: np.ndarray  # its Outcome code


def _episode_log(record: Path) -> EpisodeLog | None:
    """The record's training log (``episodes.csv``); None without one."""
    if not (record / "episodes.csv").exists():
        return None
    with open(record / "episodes.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    return EpisodeLog(np.array([int(r["step"]) for r in rows]), np.array([float(r["return"]) for r in rows]),
                      np.array([int(r["outcome"]) for r in rows]))


def _smooth(x: np.ndarray, window: int) -> np.ndarray:
    """Trailing mean over ``window`` values (shorter at the start), the same length as ``x``."""
    c = np.cumsum(np.insert(x, 0, 0.0))
    lo = np.maximum(np.arange(1, x.size + 1) - window, 0)
    return (c[1:] - c[lo]) / (np.arange(1, x.size + 1) - lo)


def _grid(n: int, panel: tuple[float, float] = (4.2, 3.4), cols: int = 3, **kw):
    """A figure of ``n`` panels, at most ``cols`` a row (readable at README width); the spare ones hidden."""
    import matplotlib.pyplot as plt

    cols = max(1, min(cols, n))
    rows = -(-n // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(panel[0] * cols, panel[1] * rows), squeeze=False, **kw)
    for ax in axes.flat[n:]:
        ax.set_visible(False)
    return fig, list(axes.flat[:n])


OUTCOME_COLOURS = {Outcome.LANDED: "tab:green", Outcome.HARD_LANDING: "tab:red", Outcome.ATTITUDE_CRASH: "tab:purple",
                   Outcome.OUT_OF_FUEL: "tab:orange", Outcome.TIMEOUT: "tab:gray"}
RINGS_M = (1.0, 10.0)  # rings drawn around the target in Fig. 8 (where they fit its frame)


FIGURES_VERSION = 1  # of the figure records (figures.json): bump when what a figure shows changes outside this module


def _figures(groups: dict, data: dict, records: Path, out: Path, bounds: dict, study) -> list[tuple[str, str, str | None]]:
    """Draw and save Figs. 5-8 and the fuel figures; (title, file, note) of each for the report.

    The figures are a function of the records they draw, the bounds, the landers, the code that
    draws them (this module, the colours, the outcome names, the optimum's solver and its cache), the paper's
    scenario and matplotlib's version; ``figures.json`` keeps all of those (files as SHA-256)
    beside the PNGs' own, and a report rebuilt from the same, with its PNGs untouched, reuses
    them instead of drawing them again."""
    import matplotlib

    from softland import evaluate
    from softland.checkpoint import KeyedRecords, sha256_of

    kept = KeyedRecords(out, "report-figures", FIGURES_VERSION)
    inputs = {
        "records": {f"{r.name}-seed{r.seed}/{f}": sha256_of(records / f"{r.name}-seed{r.seed}" / f)
                    for rows in groups.values() for r in rows for f in ("result.json", "eval_trajectories.npz", "episodes.csv")
                    if (records / f"{r.name}-seed{r.seed}" / f).exists()},
        "rows": list(groups), "bounds": hashlib.sha256(json.dumps({k: [None if np.isnan(b) else float(b) for b in v]
                                                                  for k, v in bounds.items()}).encode()).hexdigest(),
        "landers": [study.eval_episodes, study.eval_seed], "matplotlib": matplotlib.__version__,
        # the code that draws them, and what the optimum figure solves from (the paper's landers)
        "code": {m.__name__: sha256_of(m.__file__) for m in (sys.modules[__name__], plotting, optimal, evaluate,
                                                             vector, draws, kernel, observation, ending)},
        "paper_scenario": to_dict(load_scenario()),
    }

    def untouched(result) -> str | None:  # (a result of another shape is refused by KeyedRecords.read)
        for fname, digest in result["png_sha256"].items():
            if not (out / fname).is_file() or sha256_of(out / fname) != digest:
                return f"{fname} is not the figure it drew"
        return None

    result, _ = kept.read(inputs, untouched, name="figures")
    if result is not None:
        return [tuple(f) for f in result["figures"]]
    drawn = _draw_figures(groups, data, records, out, bounds, study)
    kept.save(inputs, {"figures": drawn, "png_sha256": {fname: sha256_of(out / fname) for _, fname, _ in drawn}}, name="figures")
    return drawn


def _draw_figures(groups: dict, data: dict, records: Path, out: Path, bounds: dict, study) -> list[tuple[str, str, str | None]]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    learners = [n for n, rows in groups.items() if rows[0].config]
    budget = budget_rows(groups)  # 1.1M-4.4M env steps: against episodes, in a figure of their own
    by_steps = [n for n in learners if n not in budget]
    drawn = []
    if by_steps:
        fig, unlogged = fig5_training_curves(groups, by_steps, records)
        note = (f"No training log is recorded for {', '.join(unlogged)}: these trials ran before records were "
                "committed and their run directories are gone; re-running them costs about 40 core-minutes each "
                "and would retrain policies whose Table 5 rows are committed (docs/experiments-log.md).") if unlogged else None
        drawn.append((fig, "Fig. 5: episode reward during training (one panel per reward; mean and min–max over seeds)",
                      "fig5_rewards.png", note))
    if budget and any(_episode_log(records / f"{n}-seed{r.seed}") is not None for n in budget for r in groups[n]):
        drawn.append((fig5_as_printed(groups, budget, records),
                      "Fig. 5 as the paper draws it: the budget rows' reward of each training episode (grey: seed by seed) "
                      "and its 50-episode mean (red: mean over seeds), against episodes", "fig5_budget_rewards.png",
                      "Dashed: what the paper's text says of its Fig. 5 (DDPG between 100 and 400, TD3 converging at 450, "
                      "SAC at 500)."))
    drawn += [
        (fig6_velocity_tracking(groups, data), "Fig. 6: velocity tracking, v_d = 0, v_b0 = (−2, 2, 10) m/s", "fig6_velocity_tracking.png", None),
        (fig7_trajectories(data), f"Fig. 7: landing trajectories ({FIG7_LANDERS} landers, first seed), coloured by outcome",
         "fig7_trajectories.png", None),
        (fig8_landing_points(data), "Fig. 8: where every seed's landers ended (each panel at its own scale; rings: "
                                     f"{' and '.join(f'{r:g}' for r in RINGS_M)} m around the target)",
         "fig8_landing_points.png", None),
    ]
    if bounds:
        drawn.append((fuel_against_bound(data, bounds), "Fuel used against each lander's convex optimum (soft landings, all seeds)",
                      "fuel_vs_bound.png", None))
        drawn.append((trajectories_against_optimum(data, study, out / "bounds"),
                      "Trajectories beside the fuel-optimal ones (first seed, three landers)", "trajectories_vs_optimal.png",
                      "Dashed: the convex optimum from the same initial state, whose propellant is the lander's fuel bound "
                      "(`softland.optimal`)."))
    for fig, _, fname, _ in drawn:
        if fig.get_layout_engine() is None:  # a figure that lays itself out keeps its own
            fig.tight_layout()
        png = io.BytesIO()
        fig.savefig(png, format="png", dpi=100)
        plt.close(fig)
        write_bytes_atomic(out / fname, [png.getvalue()])
    return [(title, fname, note) for _, title, fname, note in drawn]


def fig5_training_curves(groups: dict, learners: list[str], records: Path):
    """Every learning row against env steps: one panel per task and reward (returns are comparable
    only under one reward), one colour per row, the mean over seeds and their min-max band. Rows
    without a recorded training log are left out (and returned, for the report to say so); a
    panel none of whose rows has a log is not drawn."""
    colours = row_colours(learners)
    panels: dict[str, list] = {}
    unlogged = []
    for name in learners:
        logs = {r.seed: _episode_log(records / f"{name}-seed{r.seed}") for r in groups[name]}
        unlogged += [f"{name} seed {seed}" for seed, c in logs.items() if c is None]
        curves = [c for c in logs.values() if c is not None and c[0].size]  # a log with no finished episode draws nothing
        if curves:
            scenario = groups[name][0].scenario
            key = json.dumps(scenario["reward"], sort_keys=True) + json.dumps(scenario["reference"]["mode"])
            panels.setdefault(key, []).append((name, curves))
    fig, axes = _grid(max(len(panels), 1), panel=(4.4, 3.6), cols=2, layout="constrained")
    if not panels:
        axes[0].text(0.5, 0.5, "no training log recorded", ha="center", transform=axes[0].transAxes)
    for ax, rows in zip(axes, panels.values()):
        for name, curves in rows:
            end = min(int(c[0][-1]) for c in curves)
            grid = np.linspace(0, end, 200)
            stack = np.stack([np.interp(grid, steps, _smooth(ret, 50)) for steps, ret, _ in curves])
            ax.plot(grid, stack.mean(0), color=colours[name], lw=1.3, label=f"{name} ({len(curves)} seed{'s' * (len(curves) > 1)})")
            if len(curves) > 1:
                ax.fill_between(grid, stack.min(0), stack.max(0), color=colours[name], alpha=0.2, lw=0)
        scenario = groups[rows[0][0]][0].scenario
        reward, task = scenario["reward"], "precision task" if scenario["reference"]["mode"] == "optimal" else "the paper's task"
        ax.set_title(f"{task}: β {reward['velocity']:g}, κ {reward['constant']:g}" +
                     (f", position {reward['position']:g}" if reward.get("position") else ""), fontsize=9)
        ax.set(xlabel="env steps", ylabel="episode reward (50-episode mean)")
        ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.2), ncol=2, frameon=False)
    return fig, unlogged


PAPER_FIG5 = {"ddpg": (100.0, 400.0), "td3": (450.0, 450.0), "sac": (500.0, 500.0)}  # the text beside the paper's Fig. 5


def fig5_as_printed(groups: dict, rows: list[str], records: Path):
    """Fig. 5 as the paper draws it, for ``rows`` (the budget rows: the paper's agents at its
    budget): one panel a row, each training episode's reward (grey, every seed) and its 50-episode
    trailing mean (red: the mean over seeds, to the fewest episodes any seed has), against the
    episode's number; dashed, the paper's reading of its own curves (``PAPER_FIG5``)."""
    fig, axes = _grid(len(rows), panel=(4.4, 3.2), cols=3, layout="constrained")
    for ax, name in zip(axes, rows):
        curves = [c[1] for r in groups[name] if (c := _episode_log(records / f"{name}-seed{r.seed}")) is not None and c[1].size]
        for returns in curves:
            ax.plot(np.arange(1, returns.size + 1), returns, color="0.6", lw=0.3, alpha=0.5)
        if curves:
            n = min(c.size for c in curves)
            ax.plot(np.arange(1, n + 1), np.mean([_smooth(c[:n], 50) for c in curves], axis=0), color="darkred", lw=1.3,
                    label=f"50-episode mean ({len(curves)} seed{'s' * (len(curves) > 1)})")
        algo = groups[name][0].config["algo"] if groups[name][0].config else None
        if algo in PAPER_FIG5:
            lo, hi = PAPER_FIG5[algo]
            for k, y in enumerate(sorted({lo, hi})):
                ax.axhline(y, color="k", ls="--", lw=0.8, label="the paper's Fig. 5 (its text)" if k == 0 else None)
        ax.set_title(f"{name}", fontsize=9)
        ax.set(xlabel="episode", ylabel="episode reward")
        ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.2), ncol=2, frameon=False)  # outside the data
    return fig


def fig6_velocity_tracking(groups: dict, data: dict):
    """δv_b against time of each trial's first seed on the velocity-tracking scenario (v_d = 0),
    each panel at its own scale; rows that fly their own plan (no constant-v_d test) are named
    beneath, not drawn."""
    from matplotlib.lines import Line2D

    flown = [name for name in data if np.isfinite(data[name][0]["tracking_dv"]).any()]
    fig, axes = _grid(max(len(flown), 1), panel=(3.4, 2.8), layout="constrained")
    for ax, name in zip(axes, flown):
        dv = data[name][0]["tracking_dv"]
        t = np.arange(dv.shape[0]) * 0.2
        for k in range(3):
            ax.plot(t, dv[:, k], color=f"C{k}")
        ax.axhline(0.0, color="k", lw=0.5)
        ax.set_title(f"{name} (seed {groups[name][0].seed}): {t[-1]:.0f} s flown", fontsize=9)
        ax.set(xlabel="t (s)", ylabel="δv (m/s)")
        ax.tick_params(labelsize=7)
    fig.legend([Line2D([], [], color=f"C{k}") for k in range(3)], ["δv_bx", "δv_by", "δv_bz"], loc="outside upper center", ncol=3, fontsize=8)
    plan = [name for name in data if name not in flown]
    if plan:
        fig.supxlabel(f"Not flown (they track their own plan): {', '.join(plan)}", fontsize=8)
    return fig


def fig7_trajectories(data: dict):
    """The first FIG7_LANDERS trajectories of each trial's first seed in 3-D, coloured by outcome."""
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D

    cols = min(3, len(data))
    rows = -(-len(data) // cols)
    fig = plt.figure(figsize=(4.2 * cols, 3.8 * rows))
    for i, name in enumerate(data):
        ax = fig.add_subplot(rows, cols, i + 1, projection="3d")
        pos, outcome = data[name][0]["position"], data[name][0]["outcome"]
        for j in range(min(FIG7_LANDERS, pos.shape[0])):
            ax.plot(pos[j, :, 0], pos[j, :, 1], pos[j, :, 2], lw=0.7, color=OUTCOME_COLOURS.get(Outcome(int(outcome[j])), "k"))
        ax.scatter([0], [0], [0], color="k", marker="x", s=30)
        ax.set_title(name, fontsize=9)
        ax.set(xlabel="x (m)", ylabel="y (m)", zlabel="h (m)")
    fig.legend([Line2D([], [], color=c) for c in OUTCOME_COLOURS.values()], [OUTCOME_NAMES[o] for o in OUTCOME_COLOURS],
               loc="lower center", ncol=len(OUTCOME_COLOURS), fontsize=8)
    fig.subplots_adjust(bottom=0.08)
    return fig


def fig8_landing_points(data: dict):
    """Where every seed's landers ended, every outcome marked, with the target and rings of
    ``RINGS_M``: each panel at its own scale, framing its row's touchdowns (landed or hard), so a
    precision row's metres read beside a row that lands tens of metres out; the title says the
    scale and how many crashes ended beyond it."""
    from matplotlib.lines import Line2D

    finals = {name: (np.concatenate([d["final_position"] for d in data[name]]), np.concatenate([d["outcome"] for d in data[name]]))
              for name in data}
    fig, axes = _grid(len(data), panel=(3.4, 3.4), layout="constrained")
    circle = np.linspace(0, 2 * np.pi, 100)
    for ax, (name, (final, outcome)) in zip(axes, finals.items()):
        touchdown = np.abs(final[(outcome == Outcome.LANDED) | (outcome == Outcome.HARD_LANDING), :2])
        reach = 1.15 * max(2.0, float(touchdown.max()) if touchdown.size else RINGS_M[-1])
        for r in RINGS_M:
            if r < reach:
                ax.plot(r * np.cos(circle), r * np.sin(circle), color="k", lw=0.6, ls="--")
        ax.scatter([0], [0], color="k", marker="x", s=30, zorder=3)
        for o, colour in OUTCOME_COLOURS.items():
            m = outcome == o
            if m.any():
                ax.scatter(final[m, 0], final[m, 1], s=7, color=colour, label=f"{OUTCOME_NAMES[o]} ({int(m.sum())})")
        outside = int((np.abs(final[:, :2]) > reach).any(axis=1).sum())
        landed = int((outcome == Outcome.LANDED).sum())
        ax.set_title(f"{name}: {landed}/{len(outcome)} landed, ±{reach:.3g} m" + (f"\n{outside} crashes beyond the frame" if outside else ""),
                     fontsize=9)
        ax.set(xlabel="x (m)", ylabel="y (m)", aspect="equal", xlim=(-reach, reach), ylim=(-reach, reach))
        ax.tick_params(labelsize=7)
    fig.legend([Line2D([], [], color=c, marker="o", ls="") for c in OUTCOME_COLOURS.values()], [OUTCOME_NAMES[o] for o in OUTCOME_COLOURS],
               loc="outside upper center", ncol=len(OUTCOME_COLOURS), fontsize=8)
    return fig


def fuel_against_bound(data: dict, bounds: dict):
    """Each soft landing's propellant against its lander's bound, one colour per row, with fuel = bound."""
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8.8, 5))
    lo, hi, right = np.inf, 0.0, 0.0
    colours = row_colours(data)
    for name, arrays in data.items():
        fuel = np.concatenate([a["fuel_used"] for a in arrays])
        outcome = np.concatenate([a["outcome"] for a in arrays])
        bound = np.concatenate([bounds[name]] * len(arrays))
        landed = outcome == Outcome.LANDED
        ax.scatter(bound[landed], fuel[landed], s=9, color=colours[name], label=name)
        if landed.any():
            lo, hi = min(lo, np.nanmin(bound[landed])), max(hi, np.nanmax(fuel[landed]))
            right = max(right, np.nanmax(bound[landed]))
    if np.isfinite(lo):
        ax.plot([lo, hi], [lo, hi], "k--", lw=1, label="fuel = bound")
        ax.set_xlim(lo - 2, right + 2)
    ax.set(xlabel="convex fuel bound (kg)", ylabel="fuel used (kg)")
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))  # beside the axes: inside, it hid the 140-160 kg landings
    fig.subplots_adjust(left=0.09, right=0.76)
    return fig


def trajectories_against_optimum(data: dict, study, bounds_dir: Path, landers: int = 3):
    """Ground track (x) and altitude of a few landers of each row beside their convex fuel optimum
    (the paper's landers: the optimum that their fuel bound is)."""

    from softland.evaluate import optimum_tracks
    from softland.scenario import load_scenario

    landers = min(landers, study.eval_episodes)  # a study may fly fewer
    optima = optimum_tracks(load_scenario(), study.eval_episodes, study.eval_seed, landers, bounds_dir)
    fig, axes = _grid(landers, panel=(4.2, 3.6), sharey=True, layout="constrained")
    colours = row_colours(data)
    for j, (ax, optimum) in enumerate(zip(axes, optima)):
        for name, arrays in data.items():
            pos = arrays[0]["position"][j]
            ax.plot(np.hypot(pos[:, 0], pos[:, 1]), pos[:, 2], lw=1, color=colours[name], label=name)
        if optimum is not None:
            ax.plot(np.hypot(optimum[:, 0], optimum[:, 1]), optimum[:, 2], "k--", lw=1.5, label="optimum")
        ax.set(title=f"lander {j}", xlabel="distance from the target (m)", ylabel="h (m)")
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=5, fontsize=7, frameon=False)
    return fig
