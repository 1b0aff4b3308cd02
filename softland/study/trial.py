"""One trial, start to finish: train (or resume) it in its run directory, fly its Table 5 and
Fig. 6 landings, and return its record as data (:func:`train_and_evaluate`: a spec in, a
:class:`~softland.study.records.TrialOutput` out), so that any executor can run it.
:func:`run_trial` does it under the run directory's lock and writes the record, unless one exists.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from softland.config import from_dict, read_yaml
from softland.report import FIG7_LANDERS
from softland.rundir import DirectoryBusy, DirectoryLock, clear_run_files
from softland.study.config import TrialSpec
from softland.study.records import TrainInfo, TrialOutput, TrialResult, load_record, write_record


@dataclass(frozen=True)
class Skipped:
    """A trial another live process is running."""

    name: str
    seed: int
    why: str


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


def train_and_evaluate(spec: TrialSpec, run_dir: Path) -> TrialOutput:
    """Train (or resume) one trial in ``run_dir`` and evaluate it; return its record as data."""
    import torch

    from softland.evaluate import CONTROLLERS, plan_cache

    torch.set_num_threads(1)
    run_dir.mkdir(parents=True, exist_ok=True)
    if not (run_dir / "checkpoint.pt").exists():  # scratch of a trial killed before its first checkpoint
        clear_run_files(run_dir, keep=(".lock", ".worker_pid"))  # the lock file stays: it is what other processes lock
    train_info = None
    plans = plan_cache() if spec.scenario["reference"]["mode"] == "optimal" else None  # shared with the study's other trials
    if spec.controller is not None:
        make_policy = CONTROLLERS[spec.controller]
    else:
        from softland.policy import load_policy
        from softland.runconfig import from_mapping
        from softland.trainer import Trainer

        cfg = from_mapping(spec.config)
        resume = (run_dir / "checkpoint.pt").exists()
        trainer = Trainer(cfg, run_dir, resume=resume, progress=False, plan_memo=plans)
        summary = trainer.run()
        if not summary["finished"]:
            raise RuntimeError(f"trial {spec.name} seed {spec.seed} stopped at step {summary['step']}")
        policy = load_policy(run_dir)
        make_policy = lambda env: policy  # noqa: E731
        train_info = TrainInfo(summary["step"], summary["episodes"], summary["wall_s"])
    result, arrays = evaluate_trial(spec, make_policy, train_info, plans)
    learned = spec.config is not None
    return TrialOutput(result, arrays, (run_dir / "episodes.csv").read_bytes() if learned else None,
                       (run_dir / "policy.pt").read_bytes() if learned else None)


def evaluate_trial(spec: TrialSpec, make_policy, train_info: TrainInfo | None = None, plans: dict | None = None) -> tuple[TrialResult, dict]:
    """Table 5 and Fig. 6 landings of one policy: (its result, arrays for Figs. 6-8); ``plans``: a
    plan memo (:func:`study_plans`)."""
    from softland.evaluate import run_episodes, summarize_landings
    from softland.scenario import ScenarioConfig

    scenario = from_dict(ScenarioConfig, spec.scenario)
    t_eval = time.perf_counter()
    res = run_episodes(scenario, make_policy, spec.eval_episodes, spec.eval_seed, record=True, plan_memo=plans)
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


def check_resumable(specs: list[TrialSpec]) -> None:
    """Refuse, before any training, a trial whose run directory was trained with other train.* values."""
    from softland.runconfig import from_mapping
    from softland.trainer_state import resume_changes

    for s in specs:
        run_dir = Path(s.run_dir)
        if s.config is not None and (run_dir / "checkpoint.pt").exists() and (run_dir / "config.yaml").exists():
            resume_changes(from_mapping(read_yaml(run_dir / "config.yaml")), from_mapping(s.config), run_dir)
