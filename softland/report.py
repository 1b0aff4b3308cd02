"""``results/report.md`` and its figures, generated from a study's trial results (never by hand)."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from softland.checkpoint import write_bytes_atomic, write_json
from softland.env.vector import OUTCOME_NAMES, Outcome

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


def pooled_landings(arrays: list[dict]) -> dict:
    """The landings of several records as one :func:`~softland.evaluate.run_episodes` result."""
    keys = ("outcome", "landing_error", "touchdown_speed", "fuel_used", "flight_time", "episode_return")
    return {k: np.concatenate([a[k] for a in arrays]) for k in keys}


def write_report(study, base: Path, results: list, missing: list = ()) -> Path:
    """Write report.md, table5.json and the PNG figures under the study's results_dir, from its trial records."""
    from softland.evaluate import summarize_landings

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
        "| env steps | train wall-clock min |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name, rows in groups.items():
        rates = [r.table5["success_rate"] for r in rows]
        pooled = summarize_landings(pooled_landings(data[name]))  # the same summary as every evaluation
        landed, n = pooled["outcomes"]["landed"], pooled["episodes"]
        lo, hi = pooled["success_ci95"]
        err, spd = pooled["landing_error_m"], pooled["touchdown_speed_mps"]
        fuel, flight = pooled["fuel_used_kg"], pooled["flight_time_s"]
        counts = "/".join(str(c) for c in pooled["outcomes"].values())
        algo = rows[0].algo
        paper = f"{PAPER_SUCCESS[algo]:.0%}" if algo in PAPER_SUCCESS else "–"
        steps = [r.train.env_steps for r in rows if r.train]
        wall = [r.train.wall_s / 60 for r in rows if r.train]
        std = f" ± {np.std(rates):.1%}" if len(rates) > 1 else ""
        seeds = ", ".join(str(r.seed) for r in rows)
        lines.append(
            f"| {name} | {seeds} | {paper} | {np.mean(rates):.1%}{std} | {landed}/{n} | [{lo:.1%}, {hi:.1%}] | {counts} "
            f"| {_fmt(err['median'])}, {_fmt(err['p95'])} | {_fmt(spd['median'])}, {_fmt(spd['p95'])} | {_fmt(fuel['median'])} "
            f"| {_fmt(flight['median'])} | {int(np.mean(steps)) if steps else '–'} | {_fmt(np.mean(wall) if wall else None)} |"
        )
    lines += ["", "Landing error and touchdown speed are over touchdowns (landed or hard); fuel and flight time over all episodes.", ""]
    fuel_lines, bounds = _fuel_and_precision(groups, data, study, out)
    lines += fuel_lines
    lines += ["## Trials", "", "| trial | config | overrides (deviations from it) |", "|---|---|---|"]
    for t in study.trials:
        what = f"controller `{t.controller}`" if t.controller else f"`{t.config}`"
        lines.append(f"| {t.name} | {what} | {', '.join(f'`{o}`' for o in t.overrides) or '–'} |")
    lines.append("")
    lines += ["## Tables 2–4: hyper-parameters used", ""] + _tables_2_4(groups)

    figs = _figures(groups, data, records, out, bounds, study)
    for title, fname, note in figs:
        lines += [f"## {title}", "", f"![{title}]({fname})", "", *([note, ""] if note else [])]
    lines += ["## Re-measure", "", "```", "python -m softland.experiments experiments/paper.yaml   # skips finished trials",
              "python -m softland.evaluate --policy results/policies/sac_seed0.pt --episodes 100 --seed "
              f"{study.eval_seed}", "```", ""]
    path = out / "report.md"
    write_bytes_atomic(path, ["\n".join(lines).encode()])
    _write_table5_json(study, results, out)
    return path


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


def _episode_curve(record: Path) -> np.ndarray | None:
    """Episode returns in training order; None for a record made without its training log."""
    if not (record / "episodes.csv").exists():
        return None
    with open(record / "episodes.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    return np.array([float(r["return"]) for r in rows])


def _smooth(x: np.ndarray, window: int) -> np.ndarray:
    if x.size < window:
        return x
    c = np.cumsum(np.insert(x, 0, 0.0))
    return (c[window:] - c[:-window]) / window


def _figures(groups: dict, data: dict, records: Path, out: Path, bounds: dict, study) -> list[tuple[str, str, str | None]]:
    """Draw and save Figs. 5-8 and the fuel figures; (title, file, note) of each for the report."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    learners = [n for n, rows in groups.items() if rows[0].config]
    drawn = []
    if learners:
        fig, unlogged = fig5_training_curves(groups, learners, records)
        note = (f"No training log is recorded for {', '.join(unlogged)}: these trials ran before records were "
                "committed and their run directories are gone (docs/experiments-log.md).") if unlogged else None
        drawn.append((fig, "Fig. 5: episode reward during training", "fig5_rewards.png", note))
    drawn += [
        (fig6_velocity_tracking(groups, data), "Fig. 6: velocity tracking, v_d = 0, v_b0 = (−2, 2, 10) m/s", "fig6_velocity_tracking.png", None),
        (fig7_trajectories(data), "Fig. 7: landing trajectories (30 landers, first seed)", "fig7_trajectories.png", None),
        (fig8_landing_points(data), "Fig. 8: landing points, all seeds", "fig8_landing_points.png", None),
    ]
    if bounds:
        drawn.append((fuel_against_bound(data, bounds), "Fuel used against each lander's convex optimum (soft landings, all seeds)",
                      "fuel_vs_bound.png", None))
        drawn.append((trajectories_against_optimum(data, study), "Trajectories beside the fuel-optimal ones (first seed, three landers)",
                      "trajectories_vs_optimal.png", "Dashed: the convex optimum from the same initial state (`softland.optimal`)."))
    for fig, _, fname, _ in drawn:
        fig.tight_layout()
        fig.savefig(out / fname, dpi=110)
        plt.close(fig)
    return [(title, fname, note) for _, title, fname, note in drawn]


def fig5_training_curves(groups: dict, learners: list[str], records: Path):
    """Episode reward against training episode, mean and range over seeds; (figure, trials without a log)."""
    import matplotlib.pyplot as plt

    unlogged = []
    fig, axes = plt.subplots(1, len(learners), figsize=(5 * len(learners), 3.5), squeeze=False)
    for ax, name in zip(axes[0], learners):
        logs = {r.seed: _episode_curve(records / f"{name}-seed{r.seed}") for r in groups[name]}
        curves = [_smooth(c, 50) for c in logs.values() if c is not None]
        lost = [seed for seed, c in logs.items() if c is None]
        unlogged += [f"{name} seed {seed}" for seed in lost]
        if lost:
            ax.text(0.02, 0.02, f"no training log recorded for seeds {lost}", transform=ax.transAxes, fontsize=7)
        n = min((c.size for c in curves), default=0)
        if n:
            stack = np.stack([c[:n] for c in curves])
            x = np.arange(n) + 1
            ax.plot(x, stack.mean(0), color="darkred", label="mean over seeds")
            ax.fill_between(x, stack.min(0), stack.max(0), alpha=0.3, color="salmon", label="min-max over seeds")
            ax.legend(fontsize=7)
        ax.set(title=name, xlabel="training episode", ylabel="episode reward (50-episode mean)")
    return fig, unlogged


def fig6_velocity_tracking(groups: dict, data: dict):
    """δv_b against time of each trial's first seed on the velocity-tracking scenario."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(data), figsize=(4.5 * len(data), 3.2), squeeze=False)
    for ax, name in zip(axes[0], data):
        dv = data[name][0]["tracking_dv"]
        t = np.arange(dv.shape[0]) * 0.2
        for k, lab in enumerate(("δv_bx", "δv_by", "δv_bz")):
            ax.plot(t, dv[:, k], label=lab)
        ax.set(title=f"{name} (seed {groups[name][0].seed})", xlabel="t (s)", ylabel="velocity deviation (m/s)")
        ax.legend(fontsize=7)
    return fig


def fig7_trajectories(data: dict):
    """The first FIG7_LANDERS trajectories of each trial's first seed, in 3-D."""
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(4.5 * len(data), 4))
    for i, name in enumerate(data):
        ax = fig.add_subplot(1, len(data), i + 1, projection="3d")
        pos = data[name][0]["position"]
        for j in range(min(FIG7_LANDERS, pos.shape[0])):
            ax.plot(pos[j, :, 0], pos[j, :, 1], pos[j, :, 2], lw=0.7)
        ax.set(title=name, xlabel="x (m)", ylabel="y (m)", zlabel="h (m)")
    return fig


def fig8_landing_points(data: dict):
    """Where every seed's landers touched down, landed and hard landings apart."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(data), figsize=(4 * len(data), 4), squeeze=False)
    for ax, name in zip(axes[0], data):
        final = np.concatenate([d["final_position"] for d in data[name]])
        outcome = np.concatenate([d["outcome"] for d in data[name]])
        for o, color in ((Outcome.LANDED, "tab:green"), (Outcome.HARD_LANDING, "tab:red")):
            m = outcome == o
            ax.scatter(final[m, 0], final[m, 1], s=8, color=color, label=f"{OUTCOME_NAMES[o]} ({int(m.sum())})")
        ax.set(title=name, xlabel="x (m)", ylabel="y (m)", aspect="equal")
        ax.legend(fontsize=7)
    return fig


def fuel_against_bound(data: dict, bounds: dict):
    """Each soft landing's propellant against its lander's bound, one colour per row, with fuel = bound."""
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.5, 5))
    lo, hi, right = np.inf, 0.0, 0.0
    for name, arrays in data.items():
        fuel = np.concatenate([a["fuel_used"] for a in arrays])
        outcome = np.concatenate([a["outcome"] for a in arrays])
        bound = np.concatenate([bounds[name]] * len(arrays))
        landed = outcome == Outcome.LANDED
        ax.scatter(bound[landed], fuel[landed], s=9, label=name)
        if landed.any():
            lo, hi = min(lo, np.nanmin(bound[landed])), max(hi, np.nanmax(fuel[landed]))
            right = max(right, np.nanmax(bound[landed]))
    if np.isfinite(lo):
        ax.plot([lo, hi], [lo, hi], "k--", lw=1, label="fuel = bound")
        ax.set_xlim(lo - 2, right + 2)
    ax.set(xlabel="convex fuel bound (kg)", ylabel="fuel used (kg)")
    ax.legend(fontsize=7, ncol=2)
    return fig


def trajectories_against_optimum(data: dict, study, landers: int = 3):
    """Ground track (x) and altitude of a few landers of each row beside the convex optimum."""
    import matplotlib.pyplot as plt

    from softland.env.vector import VectorLanderEnv
    from softland.optimal import fuel_bound_problem
    from softland.scenario import load_scenario

    scenario = load_scenario()
    env = VectorLanderEnv(study.eval_episodes, scenario)
    env.reset(seed=study.eval_seed)
    problem = fuel_bound_problem(scenario)
    fig, axes = plt.subplots(1, landers, figsize=(5 * landers, 4), squeeze=False)
    for j, ax in enumerate(axes[0]):
        s = env.state[j]
        plan = problem.solve_free_time(s[0:3], s[3:6], s[13])
        for name, arrays in data.items():
            pos = arrays[0]["position"][j]
            ax.plot(np.hypot(pos[:, 0], pos[:, 1]), pos[:, 2], lw=1, label=name)
        if plan is not None:
            ax.plot(np.hypot(plan.position[:, 0], plan.position[:, 1]), plan.position[:, 2], "k--", lw=1.5, label="optimum")
        ax.set(title=f"lander {j}", xlabel="distance from the target (m)", ylabel="h (m)")
        ax.legend(fontsize=6)
    return fig
