"""Hyper-parameter sweeps on Ray Tune: Optuna's search, the ASHA scheduler (the ``ray`` extra).

    python -m softland.sweep experiments/sweeps/sac-precision.yaml [--resume] [--address ADDR]

A sweep file names a base run config, a search space over any dotted config key, the trials,
the seeds per trial and the budget per seed (docs/scale-out.md has a full example):

    name: sac-precision-lr
    base: ../sac-precision.yaml        # relative to this file
    space:
      agent.actor_lr: {loguniform: [1.0e-4, 1.0e-3]}
      agent.batch_size: {choice: [64, 128, 256]}
      train.n_step: {int: [1, 5]}
    trials: 100
    seeds: 1                           # each trial trains this many seeds in lockstep
    budget: 100000                     # env steps per seed (train.total_steps)
    eval_every: 10000                  # env steps between reports (train.eval_every)

The metric is the success rate on fresh validation landers (``validation``: SeedSequence 31337
by default, disjoint from Table 5's and from the in-training evaluation's), the mean over the
trial's seeds, reported after every in-training evaluation so that ASHA can stop poor trials.
``--resume`` continues an interrupted sweep (``Tuner.restore``) without rerunning finished
trials; failed trials are retried (``max_failures``). Output, next to the sweep's Ray results:
``SWEEP.md`` (every trial, best first) and ``SWEEP-best.yaml`` (the best trial's resolved run
config, ready for ``python -m softland.train --config``).
"""

from __future__ import annotations

import argparse
import copy
import json
import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from softland.checkpoint import write_json
from softland.config import (
    ConfigError,
    apply_overrides,
    check,
    check_plain_name,
    find_config,
    from_dict,
    outputs_base,
    read_yaml,
    shipped_names,
    to_dict,
)
from softland.hooks import Hook
from softland.runconfig import MAX_SEED
from softland.version import __version__

SPACES = ("uniform", "loguniform", "choice", "int")


@dataclass(frozen=True)
class ValidationConfig:
    episodes: int = 100
    seed: int = 31337  # the validation landers every configuration choice here is made on

    def __post_init__(self):
        check(1 <= self.episodes <= 100_000, "episodes", f"must be in [1, 100000], got {self.episodes}")
        check(0 <= self.seed <= MAX_SEED, "seed", f"must be in [0, {MAX_SEED}], got {self.seed}")
        check(self.seed not in (20211201, 1000003), "seed", "must differ from the Table 5 (20211201) and in-training (1000003) seeds")


@dataclass(frozen=True)
class SweepConfig:
    name: str
    base: str  # run config, relative to the sweep file
    space: dict[str, dict[str, tuple[Any, ...]]]  # key -> {kind: values}
    trials: int = 20
    seeds: int = 1
    budget: int = 100_000
    eval_every: int = 10_000
    grace: int = 0  # ASHA's grace period in env steps (0: one evaluation)
    validation: ValidationConfig = field(default_factory=ValidationConfig)
    max_failures: int = 2
    storage: str = "../../runs/sweeps"  # Ray Tune's storage, relative to the sweep file

    def __post_init__(self):
        check_plain_name(self.name, "name")
        check(bool(self.space), "space", "name at least one dotted config key to search")
        for key, spec in self.space.items():
            check(not any(key == k or key.startswith(k + ".") for k in SET_BY_THE_SWEEP), f"space.{key}",
                  f"is set by the sweep itself ({', '.join(SET_BY_THE_SWEEP)}: budget, eval_every and seeds say them)")
            check(len(spec) == 1 and next(iter(spec)) in SPACES, f"space.{key}", f"exactly one of {list(SPACES)}, got {sorted(spec)}")
            kind, values = next(iter(spec.items()))
            if kind == "choice":
                check(len(values) >= 1, f"space.{key}.choice", "needs at least one value")
            else:
                check(len(values) == 2 and values[0] < values[1], f"space.{key}.{kind}", f"needs [low, high] with low < high, got {values}")
                check(kind != "loguniform" or values[0] > 0, f"space.{key}.loguniform", "needs low > 0")
                check(kind != "int" or all(isinstance(v, int) for v in values), f"space.{key}.int", "needs integer bounds")
                check(kind == "int" or all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values),
                      f"space.{key}.{kind}", f"needs numbers, got {values}")
        check(1 <= self.trials <= 100_000, "trials", f"must be in [1, 100000], got {self.trials}")
        check(1 <= self.seeds <= 100, "seeds", f"must be in [1, 100], got {self.seeds}")
        check(1 <= self.eval_every <= self.budget, "eval_every", f"must be in [1, budget {self.budget}], got {self.eval_every}")
        check(0 <= self.grace <= self.budget, "grace", f"must be in [0, budget {self.budget}], got {self.grace}")
        check(0 <= self.max_failures <= 100, "max_failures", f"must be in [0, 100], got {self.max_failures}")


def load_sweep(path: str | Path) -> tuple[SweepConfig, dict]:
    """The sweep (a file, or a shipped one by name) and its base run config, resolved, every sampled
    key checked against it now."""
    from softland.runconfig import from_mapping, resolve

    path = find_config(str(path), "sweep")
    sweep = from_dict(SweepConfig, read_yaml(path))
    base_path = path.parent / sweep.base
    try:
        base = resolve(read_yaml(base_path), base_path.parent)
    except ConfigError as e:
        raise ConfigError("base", f"{base_path}: {e}") from None
    for key, spec in sweep.space.items():  # every key must exist and take the space's values
        kind, values = next(iter(spec.items()))
        for v in values:
            try:
                from_mapping(with_params(base, sweep, {key: v}, seed=0))
            except ConfigError as e:
                raise ConfigError(f"space.{key}", f"{v!r} does not fit the base config: {e}") from None
    _check_types(sweep, base)
    return sweep, base


def _check_types(sweep: SweepConfig, base: dict) -> None:
    """A uniform or loguniform range over a key that takes integers samples fractions no trial can take."""
    from softland.runconfig import from_mapping

    for key, spec in sweep.space.items():
        kind, values = next(iter(spec.items()))
        if kind in ("uniform", "loguniform"):
            v = values[0] + 0.37 * (values[1] - values[0])  # a value such a range draws
            try:
                from_mapping(with_params(base, sweep, {key: float(v)}, seed=0))
            except ConfigError as e:
                raise ConfigError(f"space.{key}.{kind}", f"draws fractions such as {v!r}, which the base config refuses ({e}); use int") from None


SET_BY_THE_SWEEP = ("train.total_steps", "train.eval_every", "train.seed", "train.selection")  # see with_params


def with_params(base: dict, sweep: SweepConfig, params: dict, seed: int) -> dict:
    """The base run config with a trial's sampled values, the sweep's budget and one seed."""
    overrides = [f"{k}={json.dumps(v)}" for k, v in params.items()]
    overrides += [f"train.total_steps={sweep.budget}", f"train.eval_every={sweep.eval_every}", f"train.seed={seed}",
                  "train.selection.mode=last", "train.selection.episodes=0"]
    return apply_overrides(copy.deepcopy(base), overrides)


def search_space(sweep: SweepConfig) -> dict:
    from ray import tune

    out = {}
    for key, spec in sweep.space.items():
        kind, values = next(iter(spec.items()))
        out[key] = {"uniform": lambda v: tune.uniform(*v), "loguniform": lambda v: tune.loguniform(*v), "choice": tune.choice,
                    "int": lambda v: tune.randint(v[0], v[1] + 1)}[kind](values)
    return out


class ValidationHook(Hook):
    """After each in-training evaluation at or past ``target`` env steps: the success on the sweep's
    validation landers, kept in ``run_dir/validation.json`` by step; then the run stops there."""

    def __init__(self, run_dir: Path, episodes: int, seed: int, target: int):
        self.path, self.episodes, self.seed, self.target = run_dir / "validation.json", episodes, seed, target

    def on_evaluate(self, trainer, evaluation) -> None:
        if trainer.step < self.target:
            return
        success = trainer.task.evaluate(trainer.act_deterministic, self.episodes, self.seed).success_rate or 0.0
        write_json(self.path, {**validations(self.path.parent), str(trainer.step): success})
        trainer.request_stop()


def validations(run_dir: Path) -> dict:
    path = run_dir / "validation.json"
    return json.loads(path.read_text()) if path.exists() else {}


def clear_unresumable(run_dir: Path) -> bool:
    """A seed's start killed before its first checkpoint leaves run files but nothing to resume, and a
    fresh Trainer refuses a directory holding them: clear them (no live process holds the directory,
    its lock says). Return whether there is a checkpoint to resume from."""
    from softland.rundir import DirectoryLock, clear_run_files

    with DirectoryLock(run_dir):
        if (run_dir / "checkpoint.pt").exists():
            return True
        clear_run_files(run_dir)
        return False


def train_trial(params: dict, sweep: dict, base: dict, runs: str) -> None:
    """One Ray Tune trial: its seeds trained in lockstep, one evaluation interval at a time, each
    interval ending in a report of the seeds' mean validation success (what ASHA compares).
    A restored trial goes on from its seeds' checkpoints; an interval a seed has already
    validated is not trained again."""
    import tempfile

    import torch
    from ray import tune

    from softland.evaluate import plan_cache
    from softland.runconfig import from_mapping
    from softland.trainer import Trainer

    torch.set_num_threads(1)
    sw = from_dict(SweepConfig, sweep)
    root = Path(runs) / tune.get_context().get_trial_id()
    cfgs = [from_mapping(with_params(base, sw, params, seed=s)) for s in range(sw.seeds)]
    plans = plan_cache() if cfgs[0].gym_env is None and cfgs[0].env.reference.mode == "optimal" else None  # shared by the sweep's trials
    reported = 0
    checkpoint = tune.get_checkpoint()
    if checkpoint is not None:
        with checkpoint.as_directory() as d:
            reported = json.loads((Path(d) / "progress.json").read_text())["env_steps"]
    root.mkdir(parents=True, exist_ok=True)
    with open(root / "attempts.log", "a") as f:  # one line per start of this trial: a restored sweep adds none for finished ones
        f.write(f"{time.strftime('%Y-%m-%d %H:%M:%S')} started at {reported} env steps\n")
    while reported < sw.budget:
        target = min(reported + sw.eval_every, sw.budget)
        successes, steps = [], []
        for s, cfg in enumerate(cfgs):
            run_dir = root / f"seed{s}"
            done = {int(k): v for k, v in validations(run_dir).items() if int(k) >= target}
            if not done:
                hook = ValidationHook(run_dir, sw.validation.episodes, sw.validation.seed, target)
                Trainer(cfg, run_dir, resume=clear_unresumable(run_dir), progress=False, hooks=[hook], plan_memo=plans).run()
                done = {int(k): v for k, v in validations(run_dir).items() if int(k) >= target}
            step = min(done)
            successes.append(done[step])
            steps.append(step)
        reported = max(steps)
        with tempfile.TemporaryDirectory() as d:
            (Path(d) / "progress.json").write_text(json.dumps({"env_steps": reported}))
            tune.report({"success": float(sum(successes) / len(successes)), "env_steps": reported},
                        checkpoint=tune.Checkpoint.from_directory(d))


def run_sweep(path: str | Path, resume: bool = False, address: str | None = None) -> Path:
    """Run (or with ``resume`` continue) the sweep of ``path``; return its markdown table."""
    import ray
    from ray import tune
    from ray.tune.schedulers import ASHAScheduler
    from ray.tune.search.optuna import OptunaSearch

    sweep, base = load_sweep(path)
    storage = (outputs_base(path, find_config(str(path), "sweep")) / sweep.storage).resolve()  # never inside the installed package
    exp_dir = storage / sweep.name
    trainable = tune.with_resources(tune.with_parameters(train_trial, sweep=to_dict(sweep), base=base, runs=str(exp_dir / "runs")), {"cpu": 1})
    if not ray.is_initialized():
        ray.init(address=address, include_dashboard=False, log_to_driver=False, configure_logging=False)
    if resume:
        if not tune.Tuner.can_restore(str(exp_dir)):
            raise FileNotFoundError(f"no sweep to resume in {exp_dir}: run it without --resume first")
        tuner = tune.Tuner.restore(str(exp_dir), trainable=trainable, resume_unfinished=True, restart_errored=True)
    else:
        if exp_dir.exists():
            raise FileExistsError(f"{exp_dir} holds a sweep already: continue it with --resume, or give the sweep another name")
        scheduler = ASHAScheduler(time_attr="env_steps", max_t=sweep.budget, grace_period=max(sweep.grace, sweep.eval_every),
                                  reduction_factor=3)
        tuner = tune.Tuner(
            trainable, param_space=search_space(sweep),
            tune_config=tune.TuneConfig(metric="success", mode="max", search_alg=OptunaSearch(seed=0), scheduler=scheduler,
                                        num_samples=sweep.trials),
            run_config=tune.RunConfig(name=sweep.name, storage_path=str(storage), verbose=0,
                                      failure_config=tune.FailureConfig(max_failures=sweep.max_failures)))
    grid = tuner.fit()
    if interrupted(grid, sweep):
        raise KeyboardInterrupt  # Tune stopped on Ctrl-C and handed back what it had: no table that looks final
    return write_outputs(sweep, base, grid, exp_dir)


def interrupted(grid, sweep: SweepConfig) -> bool:
    """Whether Tune's ``fit`` came back before every trial ended (a Ctrl-C): trials missing, or some
    neither terminated (finished or stopped by ASHA) nor failed."""
    return len(grid) < sweep.trials or grid.num_terminated + grid.num_errors < len(grid)


def write_outputs(sweep: SweepConfig, base: dict, grid, exp_dir: Path) -> Path:
    """``SWEEP.md`` (every trial, best first) and ``SWEEP-best.yaml`` next to the sweep's results."""
    from softland.runconfig import from_mapping

    rows = []
    for r in grid:
        history = r.metrics_dataframe
        best = float(history["success"].max()) if history is not None and "success" in history else math.nan
        params = {k: r.config[k] for k in sweep.space}
        rows.append((best, int(r.metrics.get("env_steps", 0)) if r.metrics else 0, params, r.error is not None, r.path))
    if not rows or all(failed for _, _, _, failed, _ in rows):
        raise RuntimeError(f"every trial of sweep {sweep.name} failed ({len(rows)} trials; Ray Tune's error.txt in each trial's "
                           f"directory under {exp_dir} says why): no table and no best config")
    rows.sort(key=lambda row: (-(row[0] if row[0] == row[0] else -1.0), row[1]))
    keys = list(sweep.space)
    lines = [f"# Sweep {sweep.name}", "",
             f"{len(rows)} trials of {sweep.base}, {sweep.seeds} seed(s) each, up to {sweep.budget} env steps per seed; metric: "
             f"success on {sweep.validation.episodes} validation landers (seed {sweep.validation.seed}), the mean over seeds, "
             f"best over the trial's reports. ASHA stops trials early; 'steps' is how far each went.", "",
             "| rank | success | steps | " + " | ".join(keys) + " | |", "|---:|---:|---:|" + "---|" * len(keys) + "---|"]
    for i, (best, steps, params, failed, _) in enumerate(rows, 1):
        vals = " | ".join(f"{params[k]:.4g}" if isinstance(params[k], float) else str(params[k]) for k in keys)
        lines.append(f"| {i} | {best:.3f} | {steps} | {vals} | {'failed' if failed else ''} |")
    md = exp_dir / f"{sweep.name}.md"
    md.write_text("\n".join(lines) + "\n", encoding="utf-8")
    best_params = rows[0][2]
    best_cfg = to_dict(from_mapping(with_params(base, sweep, best_params, seed=0)))
    header = f"# The best trial of sweep {sweep.name} ({rows[0][0]:.3f} validation success): {sweep.base} with {best_params}\n"
    (exp_dir / f"{sweep.name}-best.yaml").write_text(header + yaml.safe_dump(best_cfg, sort_keys=False), encoding="utf-8")
    return md


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m softland.sweep", description=" ".join(__doc__.split("\n\n")[0].split()))
    ap.add_argument("--version", action="version", version=f"%(prog)s (softland) {__version__}")
    ap.add_argument("sweep", help=f"a sweep YAML, or a shipped one by name ({', '.join(shipped_names('sweep'))}); a shipped one by name "
                    "keeps its trials under the working directory, as a clone does")
    ap.add_argument("--resume", action="store_true", help="continue an interrupted sweep")
    ap.add_argument("--address", help="a Ray cluster to join (default: a local Ray)")
    args = ap.parse_args(argv)
    try:
        import optuna  # noqa: F401
        import ray  # noqa: F401
    except ImportError:
        print("error: sweeps need Ray Tune and Optuna: pip install 'softland-rl[ray]'", file=sys.stderr)
        return 2
    from softland import sweep as module  # not __main__: Ray ships functions of an importable module by name

    try:
        module.load_sweep(args.sweep)  # every error before Ray starts
        md = module.run_sweep(args.sweep, args.resume, args.address)
    except (ConfigError, OSError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except RuntimeError as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"interrupted: the sweep is not finished; python -m softland.sweep {args.sweep} --resume goes on", file=sys.stderr)
        return 130
    print(md.read_text())
    print(f"table: {md}\nbest config: {md.with_name(md.stem + '-best.yaml')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
