"""Ray executor and sweeps on a local Ray instance with two CPUs."""

import importlib.util
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from softland.study.config import load_study, plan_trials
from softland.study.trial import run_trial

ROOT = Path(__file__).resolve().parent.parent
# found, not imported: Ray takes seconds to import, and the worker that collects these tests may not run them
pytestmark = [pytest.mark.xdist_group("ray"),  # one worker runs these: one Ray at a time (the quick study runs beside them)
              pytest.mark.skipif(not all(importlib.util.find_spec(m) for m in ("ray", "optuna")), reason="needs ray[tune] and optuna")]
ENV = {**os.environ, "RAY_ACCEPT_CLUSTER_VERSION_MISMATCH": "1", "PYTHONPATH": str(ROOT)}


def _records(results: Path) -> dict:
    out = {}
    for rec in sorted((results / "trials").iterdir()):
        result = json.loads((rec / "result.json").read_text())["result"]
        log = (rec / "episodes.csv").read_text() if (rec / "episodes.csv").exists() else None
        out[rec.name] = (result["table5"]["outcomes"], log)
    return out


def _kill_study(tmp_path, name, steps=1600):
    """A learning trial and a controller (what an executor can change; more rows only cost time), on two workers."""
    study = {"name": name, "seeds": [0], "workers": 2, "runs_dir": str(tmp_path / name / "runs"),
             "results_dir": str(tmp_path / name / "results"), "eval_episodes": 4,
             "tracking_scenario": str(ROOT / "experiments" / "scenarios" / "velocity_tracking.yaml"),
             "trials": [{"name": "sac", "config": str(ROOT / "experiments" / "sac.yaml")}, {"name": "baseline", "controller": "baseline"}],
             "overrides": [f"train.total_steps={steps}", "train.warmup_steps=200", "train.eval_every=0", "train.checkpoint_every=400",
                           "agent.hidden=[16]", "agent.batch_size=16"]}
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(study))
    return path


def test_a_worker_killed_mid_trial_is_retried_and_resumes_exactly(tmp_path):
    study_local, base = load_study(_kill_study(tmp_path, "local"))
    for spec in plan_trials(study_local, base):  # the local executor's records (no report): what each of its workers runs, here
        run_trial(spec)
    study, storage = _kill_study(tmp_path, "ray"), tmp_path / "storage"
    driver = subprocess.Popen([sys.executable, "-m", "softland.experiments", str(study), "--executor", "ray", "--no-progress",
                               "--storage", str(storage)], cwd=tmp_path, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    run = storage / "sac-seed0"
    deadline, killed = time.time() + 240, None
    while time.time() < deadline and driver.poll() is None:
        progress = run / "progress.json"
        if progress.exists() and (run / "checkpoint.pt").exists():
            try:
                step = json.loads(progress.read_text())["step"]
            except (ValueError, KeyError):
                step = 0
            if step >= 600:  # past the first checkpoint (400), well before the end
                killed = int((run / ".worker_pid").read_text())
                os.kill(killed, signal.SIGKILL)
                break
        time.sleep(0.2)
    assert killed is not None, "the trial never got far enough to be killed"
    out, _ = driver.communicate(timeout=300)
    assert driver.returncode == 0, out.decode()[-3000:]
    assert int((run / ".worker_pid").read_text()) != killed  # another worker took the trial over
    assert "resumed" in (run / "resume.log").read_text()  # from the last checkpoint, not from zero
    episodes = (tmp_path / "ray" / "results" / "trials" / "sac-seed0" / "episodes.csv").read_text().splitlines()
    index = [int(line.split(",")[1]) for line in episodes[1:]]
    assert index == list(range(1, len(index) + 1))  # no episode twice, none missing
    local, remote = _records(tmp_path / "local" / "results"), _records(tmp_path / "ray" / "results")
    assert len(local) == 2 and local == remote  # the same outcome counts and the same training logs, trial by trial


def test_a_ray_task_without_storage_trains_in_its_own_scratch_and_leaves_none(tmp_path, monkeypatch):
    """What a Ray worker runs without --storage (the function itself, here: Ray only ships it)."""
    import tempfile

    from softland.study.executors import ray_trial
    from softland.study.records import TrialOutput

    study, base = load_study(_kill_study(tmp_path, "scratch"))
    spec = next(s for s in plan_trials(study, base) if s.name == "baseline")
    scratch = tmp_path / "scratch-tmp"
    scratch.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(scratch))
    out = ray_trial(spec, None)
    assert isinstance(out, TrialOutput) and sum(out.result.table5["outcomes"].values()) == 4
    assert list(scratch.iterdir()) == []  # its run directory went with it
    assert not (tmp_path / "scratch").exists()  # and nothing of the study was written: the driver writes the records
    run_trial(spec)  # the local executor's record of the same trial
    assert _records(tmp_path / "scratch" / "results")["baseline-seed0"][0] == out.result.table5["outcomes"]


def _sweep_file(tmp_path, budget=400):
    base = tmp_path / "base.yaml"  # small networks: the sweep's machinery is under test, not its learning
    base.write_text(yaml.safe_dump({"algo": "sac", "agent": {"hidden": [16], "batch_size": 16}, "train": {"warmup_steps": 100}}))
    sweep = {"name": "tiny", "base": str(base), "trials": 3, "seeds": 1, "budget": budget,
             "eval_every": 200, "validation": {"episodes": 4, "seed": 31337}, "storage": str(tmp_path / "sweeps"),
             "space": {"agent.actor_lr": {"loguniform": [1e-4, 1e-3]}, "agent.batch_size": {"choice": [16, 32]}}}
    path = tmp_path / "tiny.yaml"
    path.write_text(yaml.safe_dump(sweep))
    return path


def _trials(exp_dir: Path) -> dict:
    """Trial id -> (status, failures) as Tune's saved experiment state holds them (each failure
    starts the trial again, up to max_failures)."""
    out = {}
    for f in exp_dir.glob("experiment_state-*.json"):
        try:
            for state, metadata in json.loads(f.read_text())["trial_data"]:
                trial = json.loads(state)
                seen, failures = out.get(trial["trial_id"], ("", 0))
                status = seen if seen == "TERMINATED" else trial.get("status")  # finished in any saved state
                out[trial["trial_id"]] = (status, max(failures, json.loads(metadata).get("num_failures", 0)))
        except (ValueError, KeyError, IndexError):  # a file Tune is writing
            pass
    return out


def _terminated(exp_dir: Path) -> set:
    """Trial ids that Tune's saved experiment state holds as finished."""
    return {t for t, (status, _) in _trials(exp_dir).items() if status == "TERMINATED"}


def test_a_sweep_writes_its_table_and_best_config_and_resumes_without_rerunning(tmp_path):
    path = _sweep_file(tmp_path)
    cmd = [sys.executable, "-m", "softland.sweep", str(path)]
    driver = subprocess.Popen(cmd, cwd=tmp_path, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    runs = tmp_path / "sweeps" / "tiny" / "runs"
    deadline, finished = time.time() + 240, {}
    while time.time() < deadline and driver.poll() is None and not finished:
        finished = _terminated(tmp_path / "sweeps" / "tiny")  # trials Tune has saved as finished
        time.sleep(0.2)
    assert finished, "no trial finished before the deadline"
    driver.send_signal(signal.SIGKILL)  # the driver dies with the sweep unfinished
    driver.wait(timeout=60)
    subprocess.run([str(Path(sys.executable).parent / "ray"), "stop", "--force"], env=ENV, capture_output=True)  # its local Ray, orphaned
    done = subprocess.run([*cmd, "--resume"], cwd=tmp_path, env=ENV, capture_output=True, text=True, timeout=400)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    for trial in finished:  # a finished trial was not started again
        assert len((runs / trial / "attempts.log").read_text().splitlines()) == 1
    attempts = {p.parent.name: len(p.read_text().splitlines()) for p in runs.glob("*/attempts.log")}
    failures = {t: n for t, (_, n) in _trials(tmp_path / "sweeps" / "tiny").items()}
    assert len(attempts) == 3 and set(failures) == set(attempts)
    for trial, n in attempts.items():  # an interrupted trial started again once, and once more per failure Tune retried
        assert n <= 2 + failures[trial] and failures[trial] <= 2, (trial, n, failures, done.stdout[-3000:])
    table = (tmp_path / "sweeps" / "tiny" / "tiny.md").read_text()
    assert table.count("\n| ") == 4  # the header and three trials
    best = yaml.safe_load((tmp_path / "sweeps" / "tiny" / "tiny-best.yaml").read_text())
    assert best["algo"] == "sac" and best["train"]["total_steps"] == 400
    from softland.runconfig import from_mapping

    from_mapping(best)  # ready to run


def test_a_seed_killed_before_its_first_checkpoint_starts_again_from_nothing(tmp_path):
    """The start of a trial's seed killed after its first run files but before its first checkpoint
    (the sweep's kill, at the wrong moment): the next attempt clears them instead of being refused."""
    from softland.sweep import clear_unresumable

    run = tmp_path / "seed0"
    (run / "tb").mkdir(parents=True)
    (run / "episodes.csv").write_text("step,return\n")
    (run / "evals.csv").write_text("step,success\n")
    assert clear_unresumable(run) is False
    assert [p.name for p in run.iterdir()] == [".lock"]
    (run / "checkpoint.pt").write_bytes(b"x")
    (run / "episodes.csv").write_text("step,return\n")
    assert clear_unresumable(run) is True and (run / "episodes.csv").exists()  # a checkpoint: resumed, nothing cleared
    lock = subprocess.Popen([sys.executable, "-c", "import sys, time; from softland.rundir import DirectoryLock; "
                             f"DirectoryLock({str(run)!r}).acquire(); print('held', flush=True); time.sleep(30)"],
                            stdout=subprocess.PIPE, text=True, env=ENV)
    try:
        assert lock.stdout.readline().strip() == "held"
        (run / "checkpoint.pt").unlink()
        with pytest.raises(Exception, match="in use by another process"):
            clear_unresumable(run)  # a live attempt's files are never cleared
        assert (run / "episodes.csv").exists()
    finally:
        lock.kill()
        lock.wait()
