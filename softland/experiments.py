"""The study runner: every (trial, seed) of a study YAML trained, evaluated and reported.

    python -m softland.experiments experiments/paper.yaml [--quick] [--workers N] [--report-only]
    python -m softland.experiments experiments/paper.yaml --executor ray [--address ADDR] [--storage DIR]

Each trial is a pure function of plain data (:func:`train_and_evaluate`: a spec in, its
record as data out), so the executor can be local worker processes (the default, one torch
thread each) or Ray tasks on a cluster (the ``ray`` extra; docs/scale-out.md). Reruns skip
finished trials and resume interrupted ones from their checkpoints.

A trial trains in its run directory (scratch: checkpoints, tensorboard) and leaves a
*record* under ``results_dir/trials/NAME-seedK/`` (``result.json``, ``episodes.csv``,
``eval_trajectories.npz``) plus its policy under ``results_dir/policies/``. Records are
small and committed, so a fresh clone rebuilds the report and skips finished trials
without the run directories. ``result.json`` is a :class:`softland.checkpoint.KeyedRecords`
record: beside the result it keeps what the trial was made from (its config, scenario,
controller and Table 5 landers) and its policy's SHA-256. A record made from other inputs than
the study's now, or beside another policy, is an error, never silently reused.
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import dataclasses
import hashlib
import json
import multiprocessing
import shutil
import sys
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from softland.checkpoint import CheckpointError, KeyedRecords, check_output_path, sha256_of, write_bytes_atomic
from softland.config import EXPERIMENTS_DIR, ConfigError, apply_overrides, check, check_bounds, check_plain_name, from_dict, read_yaml, to_dict
from softland.report import FIG7_LANDERS
from softland.runconfig import MAX_SEED
from softland.rundir import DirectoryBusy, DirectoryLock, clear_run_files
from softland.version import __version__
from softland.workers import end_with_parent


@dataclass(frozen=True)
class TrialEntry:
    """A row of the study: a learning run config, or a classical ``controller``."""

    name: str
    config: str | None = None  # run config YAML relative to the study file
    controller: str | None = None  # "baseline" or "lcvx": a classical controller, evaluated once
    overrides: tuple[str, ...] = ()

    def __post_init__(self):
        check_plain_name(self.name, "name")  # it names the trial's run, record and policy files
        check((self.config is None) != (self.controller is None), "config", "give exactly one of config and controller")
        check(self.controller in (None, "baseline", "lcvx"), "controller", f"baseline or lcvx, got {self.controller!r}")


@dataclass(frozen=True)
class QuickProfile:
    seeds: tuple[int, ...] = (0,)
    eval_episodes: int = 10
    runs_dir: str = "../runs/quick"
    results_dir: str = "../runs/quick/results"
    overrides: tuple[str, ...] = ()


@dataclass(frozen=True)
class StudyConfig:
    name: str
    trials: tuple[TrialEntry, ...]
    seeds: tuple[int, ...] = (0, 1, 2)
    workers: int = 2
    runs_dir: str = "../runs/study"
    results_dir: str = "../results"
    eval_episodes: int = 100
    eval_seed: int = 20211201
    tracking_scenario: str = "scenarios/velocity_tracking.yaml"
    overrides: tuple[str, ...] = ()
    quick: QuickProfile = field(default_factory=QuickProfile)

    def __post_init__(self):
        check(len(self.trials) > 0, "trials", "need at least one trial")
        check(len(self.seeds) > 0, "seeds", "need at least one seed")
        check(self.workers >= 1, "workers", "must be >= 1")
        check(self.eval_episodes >= 1, "eval_episodes", "must be >= 1")
        check_bounds(self, seeds=(0, MAX_SEED - 16), eval_seed=(0, MAX_SEED), eval_episodes=(1, 10**6), workers=(1, 1024))
        names = [t.name for t in self.trials]
        check(len(set(names)) == len(names), "trials", f"trial names must be unique, got {names}")


def load_study(path: Path, quick: bool = False) -> tuple[StudyConfig, Path]:
    study = from_dict(StudyConfig, read_yaml(path))
    if quick:
        q = study.quick
        study = replace(study, seeds=q.seeds, eval_episodes=q.eval_episodes, runs_dir=q.runs_dir,
                        results_dir=q.results_dir, overrides=study.overrides + q.overrides)
    return study, path.resolve().parent


@dataclass(frozen=True)
class TrialSpec:
    """One (trial, seed) of a study as plain, picklable data: what :func:`run_trial` needs."""

    name: str
    seed: int
    run_dir: str  # scratch: checkpoints, tensorboard
    record_dir: str  # results/trials/NAME-seedK: committed
    policy_path: str  # results/policies/NAME_seedK.pt
    config: dict | None  # the resolved run config; None for a classical controller
    controller: str | None  # "baseline", "lcvx", or None for a learning trial
    scenario: dict  # the scenario its policy is evaluated on
    tracking_scenario: dict  # Fig. 6's scenario (data, so that a remote worker needs no files)
    eval_episodes: int
    eval_seed: int

    @property
    def total_steps(self) -> int:
        return self.config["train"]["total_steps"] if self.config else 0


@dataclass(frozen=True)
class TrainInfo:
    env_steps: int
    episodes: int | None
    wall_s: float
    recovered: str | None = None  # records rebuilt from an older report say what was lost


@dataclass(frozen=True)
class TrialResult:
    """A finished trial: ``result.json`` of its record."""

    name: str
    seed: int
    table5: dict  # :func:`softland.evaluate.summarize_landings` of its Table 5 landings
    eval_wall_s: float
    config: dict | None
    scenario: dict
    train: TrainInfo | None = None

    @property
    def algo(self) -> str | None:
        return self.config["algo"] if self.config else None

    @classmethod
    def from_json(cls, data: dict) -> TrialResult:
        train = data.get("train")
        return cls(**{**data, "train": TrainInfo(**train) if train else None})


@dataclass(frozen=True)
class Skipped:
    """A trial another live process is running."""

    name: str
    seed: int
    why: str


def plan_trials(study: StudyConfig, base: Path) -> list[TrialSpec]:
    """The (trial, seed) specs of a study, every config validated now, not in a worker."""
    from softland.runconfig import from_mapping, resolve
    from softland.scenario import ScenarioConfig, load_scenario

    specs = []
    tracking_path = base / study.tracking_scenario  # Fig. 6's scenario: beside the study, else the packaged one
    tracking = to_dict(load_scenario(tracking_path if tracking_path.exists() else EXPERIMENTS_DIR / study.tracking_scenario))
    for entry in study.trials:
        for seed in study.seeds[:1] if entry.controller else study.seeds:
            if entry.controller:  # a controller flies the paper scenario, changed only by env.* overrides
                bad = [o for o in entry.overrides if not o.startswith("env.")]
                check(not bad, f"trials.{entry.name}.overrides", f"a controller trial takes only env.* overrides, got {bad}")
                env_overrides = [o for o in (*entry.overrides, *study.overrides) if o.startswith("env.")]
                cfg, scenario = None, apply_overrides({"env": to_dict(load_scenario())}, env_overrides)["env"]
                scenario = to_dict(from_dict(ScenarioConfig, scenario, "env"))
            else:
                path = base / entry.config
                data = resolve(read_yaml(path), path.parent)
                # the study's overrides (and --quick's) come last, so they win over a trial's own
                data = apply_overrides(data, [*entry.overrides, *study.overrides, f"train.seed={seed}"])
                cfg = to_dict(from_mapping(data))  # validates now, not in a worker
                scenario = cfg["env"]
            results = (base / study.results_dir).resolve()
            specs.append(TrialSpec(
                name=entry.name, seed=seed,
                run_dir=str((base / study.runs_dir / f"{entry.name}-seed{seed}").resolve()),
                record_dir=str(results / "trials" / f"{entry.name}-seed{seed}"),
                policy_path=str(results / "policies" / f"{entry.name}_seed{seed}.pt"),
                config=cfg, controller=entry.controller, scenario=scenario,
                tracking_scenario=tracking,
                eval_episodes=study.eval_episodes, eval_seed=study.eval_seed,
            ))
    return specs


def run_trial(spec: TrialSpec) -> TrialResult | Skipped:
    """Train (or resume) one trial, evaluate it for Table 5 and Figs. 6-8, write its record.

    A trial whose record exists is not rerun; a trial that another live process runs is skipped.
    """
    record = Path(spec.record_dir)
    if (record / "result.json").exists():
        return load_record(spec)
    run_dir = Path(spec.run_dir)
    try:
        lock = DirectoryLock(run_dir, "trial").acquire()
    except DirectoryBusy as e:
        return Skipped(spec.name, spec.seed, str(e))
    try:
        if (record / "result.json").exists():  # the other process finished it before we took the lock
            return load_record(spec)
        return _train_and_record(spec, run_dir)
    finally:
        lock.release()


def _train_and_record(spec: TrialSpec, run_dir: Path) -> TrialResult:
    output = train_and_evaluate(spec, run_dir)
    write_record(spec, output)
    return output.result


@dataclass(frozen=True)
class TrialOutput:
    """Everything a finished trial leaves in ``results/``, as data: what a remote worker sends back."""

    result: TrialResult
    arrays: dict  # eval_trajectories.npz
    episodes_csv: bytes | None  # the training log; None for a controller
    policy: bytes | None  # the policy file


def train_and_evaluate(spec: TrialSpec, run_dir: Path) -> TrialOutput:
    """Train (or resume) one trial in ``run_dir`` and evaluate it; return its record as data."""
    import torch

    from softland.evaluate import CONTROLLERS

    torch.set_num_threads(1)
    run_dir.mkdir(parents=True, exist_ok=True)
    if not (run_dir / "checkpoint.pt").exists():  # scratch of a trial killed before its first checkpoint
        clear_run_files(run_dir, keep=(".lock", ".worker_pid"))  # the lock file stays: it is what other processes lock
    train_info = None
    if spec.controller is not None:
        make_policy = CONTROLLERS[spec.controller]
    else:
        from softland.policy import load_policy
        from softland.runconfig import from_mapping
        from softland.trainer import Trainer

        cfg = from_mapping(spec.config)
        resume = (run_dir / "checkpoint.pt").exists()
        trainer = Trainer(cfg, run_dir, resume=resume, progress=False)
        summary = trainer.run()
        if not summary["finished"]:
            raise RuntimeError(f"trial {spec.name} seed {spec.seed} stopped at step {summary['step']}")
        policy = load_policy(run_dir)
        make_policy = lambda env: policy  # noqa: E731
        train_info = TrainInfo(summary["step"], summary["episodes"], summary["wall_s"])
    result, arrays = evaluate_trial(spec, make_policy, train_info)
    learned = spec.config is not None
    return TrialOutput(result, arrays, (run_dir / "episodes.csv").read_bytes() if learned else None,
                       (run_dir / "policy.pt").read_bytes() if learned else None)


def evaluate_trial(spec: TrialSpec, make_policy, train_info: TrainInfo | None = None) -> tuple[TrialResult, dict]:
    """Table 5 and Fig. 6 landings of one policy: (its result, arrays for Figs. 6-8)."""
    from softland.evaluate import run_episodes, summarize_landings
    from softland.scenario import ScenarioConfig

    scenario = from_dict(ScenarioConfig, spec.scenario)
    t_eval = time.perf_counter()
    res = run_episodes(scenario, make_policy, spec.eval_episodes, spec.eval_seed, record=True)
    # Fig. 6 flies the trial's policy, so the tracking scenario takes the trial's observation layout;
    # a policy that tracks its own plan (reference.mode optimal) has no constant-v_ref test to fly
    if scenario.reference.mode == "optimal":
        tracking = {"trajectory_dv_body": np.full((1, 1, 3), np.nan)}
    else:
        tracking_scenario = replace(from_dict(ScenarioConfig, spec.tracking_scenario), observation=scenario.observation)
        tracking = run_episodes(tracking_scenario, make_policy, 1, spec.eval_seed, record=True)
    arrays = {
        "position": res["trajectory_position"][:FIG7_LANDERS].astype(np.float32),
        "final_position": res["final_position"],
        "outcome": res["outcome"],
        "tracking_dv": tracking["trajectory_dv_body"][0].astype(np.float32),
        **{k: res[k] for k in ("landing_error", "touchdown_speed", "fuel_used", "flight_time", "episode_return")},
    }
    result = TrialResult(spec.name, spec.seed, summarize_landings(res), time.perf_counter() - t_eval, spec.config, spec.scenario, train_info)
    return result, arrays


RECORD_VERSION = 1  # of the trial records (result.json): bump when what a record holds changes


def record_inputs(spec: TrialSpec) -> dict:
    """What a trial's record answers for: a record of other inputs is never used."""
    return {"config": spec.config, "scenario": spec.scenario, "controller": spec.controller,
            "eval_episodes": spec.eval_episodes, "eval_seed": spec.eval_seed}


def _record_changes(stored, wanted) -> list[str]:
    if not isinstance(stored, dict):
        return ["no inputs"]
    return (config_changes(_with_defaults(stored.get("config"), "config"), wanted["config"])
            + config_changes(_with_defaults(stored.get("scenario"), "scenario"), wanted["scenario"])
            + [f"{k}: {stored.get(k)!r} -> {wanted[k]!r}" for k in ("controller", "eval_episodes", "eval_seed") if stored.get(k) != wanted[k]])


def _with_defaults(recorded, kind: str):
    """A recorded run config or scenario with every key added since filled in with its default,
    so that a study setting a new key to anything but its default no longer matches the record.
    A record holding a key the schema no longer has is compared on the keys both hold."""
    from softland.runconfig import from_mapping
    from softland.scenario import ScenarioConfig

    if not isinstance(recorded, dict):
        return recorded
    try:
        return to_dict(from_mapping(recorded)) if kind == "config" else to_dict(from_dict(ScenarioConfig, recorded, "env"))
    except (ConfigError, TypeError, ValueError):
        return recorded


def _records(record_dir: str | Path) -> KeyedRecords:
    return KeyedRecords(record_dir, "trial", RECORD_VERSION, _record_changes)


def write_record(spec: TrialSpec, output: TrialOutput) -> None:
    """Write a finished trial's record (its result, landings and training log) and its policy."""
    record = Path(spec.record_dir)
    tmp = record.with_name(record.name + ".tmp")
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    np.savez_compressed(tmp / "eval_trajectories.npz", **output.arrays)
    if output.episodes_csv is not None:
        (tmp / "episodes.csv").write_bytes(output.episodes_csv)
    if output.policy is not None:
        Path(spec.policy_path).parent.mkdir(parents=True, exist_ok=True)
        write_bytes_atomic(Path(spec.policy_path), [output.policy])
    result = {k: v for k, v in dataclasses.asdict(output.result).items() if k not in ("config", "scenario")}
    result["policy_sha256"] = hashlib.sha256(output.policy).hexdigest() if output.policy is not None else None
    _records(tmp).write(record_inputs(spec), result, name="result")  # last: a record with result.json is complete
    shutil.rmtree(record, ignore_errors=True)
    tmp.replace(record)


class StaleRecordError(ValueError):
    """A committed record was made from other inputs than the study asks for now."""


def _flat(d, prefix: str = "") -> dict:
    if not isinstance(d, dict):
        return {prefix: d}
    out = {}
    for k, v in d.items():
        out.update(_flat(v, f"{prefix}.{k}" if prefix else str(k)))
    return out


def config_changes(recorded, wanted) -> list[str]:
    """``key: recorded -> wanted`` for every key both configs hold with different values.

    A key only one side holds is an option added after the record, whose default keeps
    the behaviour the record was made with, so it is not a change.
    """
    a, b = _flat(recorded), _flat(wanted)
    norm = lambda v: list(v) if isinstance(v, tuple) else v  # noqa: E731  (YAML/JSON lists vs tuples)
    return [f"{k}: {a[k]!r} -> {b[k]!r}" for k in sorted(a.keys() & b.keys()) if norm(a[k]) != norm(b[k])]


def _implausible_record(spec: TrialSpec, result) -> str | None:
    """What makes ``result`` no record of ``spec``'s landings, or None (a result of another shape
    is refused by :meth:`KeyedRecords.read`, which runs this check)."""
    if (result["name"], result["seed"]) != (spec.name, spec.seed):
        return f"the record of {result['name']} seed {result['seed']}"
    table5 = result["table5"]
    if table5["episodes"] != spec.eval_episodes or sum(table5["outcomes"].values()) != spec.eval_episodes:
        return f"{table5['episodes']} landings, {sum(table5['outcomes'].values())} outcomes, for {spec.eval_episodes} Table 5 landers"
    if abs(table5["success_rate"] - table5["outcomes"]["landed"] / spec.eval_episodes) > 1e-9:
        return f"a success rate of {table5['success_rate']} for {table5['outcomes']['landed']} landed"
    recorded = result["policy_sha256"]
    if spec.config is not None:
        policy = Path(spec.policy_path)
        if not policy.is_file():
            return f"its policy {policy} is missing"
        if sha256_of(policy) != recorded:
            return f"{policy} is not the policy it was made with (SHA-256 differs)"
    return None


def load_record(spec: TrialSpec) -> TrialResult:
    """A trial's recorded result, checked against the spec it should answer."""
    record = Path(spec.record_dir)
    result, problem = _records(record).read(record_inputs(spec), lambda r: _implausible_record(spec, r), name="result")
    if problem:
        raise StaleRecordError(
            f"record {record} of trial {spec.name} seed {spec.seed} is {problem}; delete it (and its run directory "
            f"{spec.run_dir}) to rerun the trial"
        )
    fields = {k: v for k, v in result.items() if k != "policy_sha256"}
    try:
        return TrialResult.from_json({**fields, "config": spec.config, "scenario": spec.scenario})
    except TypeError as e:  # fields this softland does not know, or lacks
        raise StaleRecordError(f"record {record} of trial {spec.name} seed {spec.seed} is not a trial record this softland reads ({e}); "
                               f"delete it (and its run directory {spec.run_dir}) to rerun the trial") from None


def _progress(specs: list[TrialSpec]) -> tuple[int, int]:
    done = total = 0
    for s in specs:
        steps = s.total_steps
        total += steps
        p = Path(s.run_dir)
        if (Path(s.record_dir) / "result.json").exists():
            done += steps
        elif (p / "progress.json").exists():
            try:
                done += json.loads((p / "progress.json").read_text())["step"]
            except (ValueError, KeyError):
                pass
    return done, total


def run_study(study: StudyConfig, specs: list[TrialSpec], workers: int | None = None, progress: bool = True) -> list[TrialResult]:
    """Run ``specs`` (skipping finished ones) in worker processes, with one progress bar for all."""
    from tqdm import tqdm

    workers = workers or study.workers
    results: list[TrialResult] = []
    done0, total = _progress(specs)
    bar = tqdm(total=max(total, 1), initial=done0, unit="step", disable=not progress, dynamic_ncols=True, desc=study.name)
    ctx = multiprocessing.get_context("spawn")
    with cf.ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=end_with_parent) as pool:  # no orphan trains on
        futures = {pool.submit(run_trial, s): s for s in specs}
        pending = set(futures)
        while pending:
            finished, pending = cf.wait(pending, timeout=2.0)
            for f in finished:
                result = f.result()  # a failed trial raises here, with its own message
                if isinstance(result, Skipped):
                    bar.write(f"skipped {result.name} seed {result.seed}: {result.why}")
                else:
                    results.append(result)
            # the pool marks a queued call running one ahead of a free worker
            running = min(workers, sum(1 for f in pending if f.running()))
            done, _ = _progress(specs)
            bar.n = min(done, total)
            bar.set_postfix_str(f"trials done {len(results)}/{len(specs)}, running {running}, left {len(pending) - running}")
            bar.refresh()
    bar.close()
    return results


RAY_RETRIES = 3  # a trial whose worker dies is run again this many times


def ray_trial(spec: TrialSpec, storage: str | None) -> TrialOutput | Skipped:
    """One trial as a Ray task. With ``storage`` (a directory every worker sees) it trains in
    ``storage/NAME-seedK`` and a retry resumes from the last checkpoint; without, in a fresh
    local directory, so a retry starts over. The record comes back as data."""
    import os
    import tempfile

    run_dir = Path(storage) / Path(spec.run_dir).name if storage else Path(tempfile.mkdtemp(prefix=f"softland-{spec.name}-seed{spec.seed}-"))
    run_dir.mkdir(parents=True, exist_ok=True)
    (run_dir / ".worker_pid").write_text(str(os.getpid()))  # who trains here (docs/scale-out.md; the kill test reads it)
    try:
        lock = DirectoryLock(run_dir, "trial").acquire()
    except DirectoryBusy as e:
        return Skipped(spec.name, spec.seed, str(e))
    try:
        return train_and_evaluate(spec, run_dir)
    finally:
        lock.release()
        if not storage:
            shutil.rmtree(run_dir, ignore_errors=True)


def run_study_ray(study: StudyConfig, specs: list[TrialSpec], address: str | None = None, storage: Path | None = None,
                  workers: int | None = None, progress: bool = True) -> list[TrialResult]:
    """Run ``specs`` as Ray tasks (one CPU each, retried if their worker dies); the driver writes
    every record and policy as it comes back."""
    import ray
    from tqdm import tqdm

    if not ray.is_initialized():
        ray.init(address=address, num_cpus=None if address else (workers or study.workers), include_dashboard=False,
                 log_to_driver=False, configure_logging=False)
    remote = ray.remote(num_cpus=1, max_retries=RAY_RETRIES, retry_exceptions=False)(ray_trial)
    store = str(storage.resolve()) if storage else None
    specs_seen = specs
    if store:  # the driver's progress reads the run directories on the shared storage
        specs_seen = [replace(s, run_dir=str(Path(store) / Path(s.run_dir).name)) for s in specs]
    refs = {remote.remote(s, store): s for s in specs}
    results: list[TrialResult] = []
    done0, total = _progress(specs_seen) if store else (0, max(len(specs), 1))
    bar = tqdm(total=max(total, 1), initial=done0, unit="step" if store else "trial", disable=not progress, dynamic_ncols=True,
               desc=f"{study.name} (ray)")
    pending = list(refs)
    while pending:
        finished, pending = ray.wait(pending, num_returns=len(pending), timeout=2.0)
        for ref in finished:
            spec, out = refs[ref], ray.get(ref)  # a failed trial raises here, with its own message
            if isinstance(out, Skipped):
                bar.write(f"skipped {out.name} seed {out.seed}: {out.why}")
                continue
            write_record(spec, out)
            results.append(out.result)
        bar.n = min(_progress(specs_seen)[0], total) if store else len(specs) - len(pending)
        bar.set_postfix_str(f"trials done {len(results)}/{len(specs)}, running or queued {len(pending)}")
        bar.refresh()
    bar.close()
    return results


def check_resumable(specs: list[TrialSpec]) -> None:
    """Refuse, before any training, a trial whose run directory was trained with other train.* values."""
    from softland.runconfig import from_mapping
    from softland.trainer import resume_changes

    for s in specs:
        run_dir = Path(s.run_dir)
        if s.config is not None and (run_dir / "checkpoint.pt").exists() and (run_dir / "config.yaml").exists():
            resume_changes(from_mapping(read_yaml(run_dir / "config.yaml")), from_mapping(s.config), run_dir)


def finished_results(specs: list[TrialSpec]) -> tuple[list[TrialResult], list[TrialSpec]]:
    """(results of finished trials, specs not finished), in plan order."""
    done, missing = [], []
    for s in specs:
        if (Path(s.record_dir) / "result.json").exists():
            done.append(load_record(s))
        else:
            missing.append(s)
    return done, missing


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m softland.experiments", description=" ".join(__doc__.split("\n\n")[0].split()))
    ap.add_argument("--version", action="version", version=f"%(prog)s (softland) {__version__}")
    ap.add_argument("study", type=Path, help="study YAML, e.g. experiments/paper.yaml")
    ap.add_argument("--quick", action="store_true", help="the same pipeline on the study's tiny budgets")
    ap.add_argument("--workers", type=int, help="parallel trials (default: the study's)")
    ap.add_argument("--seeds", type=int, nargs="+", help="run only these seeds; the report still shows every finished one")
    ap.add_argument("--trials", nargs="+", metavar="NAME", help="run only these trials; the report still shows every finished one")
    ap.add_argument("--report-only", action="store_true", help="train nothing; rewrite the report from finished trials")
    ap.add_argument("--no-progress", action="store_true", help="no tqdm bar")
    ap.add_argument("--executor", choices=("local", "ray"), default="local",
                    help="local worker processes (default) or Ray tasks (the ray extra; docs/scale-out.md)")
    ap.add_argument("--address", help="with --executor ray: the cluster to join (e.g. auto, or host:6379); default: a local Ray")
    ap.add_argument("--storage", type=Path, help="with --executor ray: run directories on storage every worker sees, so that "
                    "a retried trial resumes from its checkpoint (default: local scratch, a retry restarts)")
    args = ap.parse_args(argv)
    if args.executor == "ray":
        try:
            import ray  # noqa: F401
        except ImportError:
            print("error: --executor ray needs Ray: pip install 'softland-rl[ray]'", file=sys.stderr)
            return 2
    elif args.address or args.storage:
        ap.error("--address and --storage are for --executor ray")
    if args.workers is not None and not 1 <= args.workers <= 1024:
        ap.error(f"--workers must be in [1, 1024], got {args.workers}")
    if args.seeds and not all(0 <= s <= MAX_SEED - 16 for s in args.seeds):
        ap.error(f"--seeds must be in [0, {MAX_SEED - 16}], got {args.seeds}")
    try:
        study, base = load_study(args.study, args.quick)
        if args.seeds:  # seeds outside the study's list join it; the report keeps every finished trial
            study = replace(study, seeds=tuple(study.seeds) + tuple(s for s in dict.fromkeys(args.seeds) if s not in study.seeds))
        specs = plan_trials(study, base)
        if not args.report_only:  # where the records, the runs and (Ray) the shared run directories go: writable, before any work
            check_output_path(base / study.results_dir, "results_dir", directory=True)
            check_output_path(base / study.runs_dir, "runs_dir", directory=True)
            if args.storage is not None:
                check_output_path(args.storage, "--storage", directory=True)
    except (ConfigError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    unknown = set(args.trials or ()) - {s.name for s in specs}
    if unknown:
        print(f"error: no trial named {sorted(unknown)} in {args.study}", file=sys.stderr)
        return 2
    try:
        _, missing = finished_results(specs)  # checks every record against the study before training
        if not args.report_only:
            chosen = [s for s in missing if (not args.trials or s.name in args.trials) and (not args.seeds or s.seed in args.seeds)]
            check_resumable(chosen)
            if args.executor == "ray":
                run_study_ray(study, chosen, args.address, args.storage, args.workers, not args.no_progress)
            else:
                run_study(study, chosen, args.workers, not args.no_progress)
        results, missing = finished_results(specs)
        if not results:
            raise OSError(f"no trial of {args.study} has a record in {(Path(base) / study.results_dir).resolve()} yet: run the study first")
    except (StaleRecordError, ConfigError, CheckpointError, OSError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    from softland.report import write_report

    out = write_report(study, base, results, missing)
    print(table5_section(out.read_text()))
    print(f"report: {out}")
    return 0


def table5_section(report: str) -> str:
    """The report's Table 5, from its heading to the next one: what a finished study prints."""
    lines = report.splitlines()
    start = next((i for i, line in enumerate(lines) if line.startswith("## Table 5")), None)
    if start is None:
        return ""
    end = next((i for i in range(start + 1, len(lines)) if lines[i].startswith("## ")), len(lines))
    return "\n".join(lines[start:end]).rstrip()


if __name__ == "__main__":
    try:
        sys.exit(main())
    except KeyboardInterrupt:
        print("interrupted: finished trials keep their records and the others their checkpoints; the same command goes on", file=sys.stderr)
        sys.exit(130)
