"""Issue 16: nothing loaded runs code, nothing run twice corrupts a record, every bad value is
refused before any work is done, and resumes and run directories keep their promises."""

import hashlib
import io
import json
import os
import pickle
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import torch
import yaml

from softland import evaluate, experiments, train
from softland.checkpoint import MAGIC, CheckpointError, load_file, save_file
from softland.hooks import Hook
from softland.policy import POLICY_FORMAT, load_policy, save_policy
from softland.runconfig import from_mapping
from softland.rundir import DirectoryBusy, DirectoryLock
from softland.study.config import load_study, plan_trials
from softland.study.trial import run_trial
from softland.trainer import Trainer

ROOT = Path(__file__).resolve().parent.parent
TINY = ["--paper", "--set", "agent.hidden=[16]", "--set", "agent.batch_size=16", "--set", "train.warmup_steps=100",
        "--set", "train.eval_every=0", "--set", "train.checkpoint_every=0", "--no-progress"]


def _cfg(steps=400, **train_kw):
    return from_mapping({"algo": "sac", "agent": {"hidden": [16], "batch_size": 16},
                         "train": {"total_steps": steps, "warmup_steps": 100, "eval_every": 0, "checkpoint_every": 0, **train_kw}})


def _one_line_error(capsys, *needles):
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("error:"), err
    assert "Traceback" not in err
    for n in needles:
        assert n in err, (n, err)
    return err


# ----------------------------------------------------------------------------- 1. untrusted files
class _Plant:
    """Unpickling this creates a file: what a hostile policy would do instead."""

    def __init__(self, path):
        self.path = str(path)

    def __reduce__(self):
        return (open, (self.path, "w"))


def _hostile_files(tmp_path, marker):
    payload = {"format": POLICY_FORMAT, "version": 1, "algo": "sac", "actor": _Plant(marker)}
    zipped = tmp_path / "zip.pt"
    torch.save(payload, zipped)
    raw = tmp_path / "raw.pt"
    raw.write_bytes(pickle.dumps(payload))
    # a correct softland header over a hostile payload: the hash is no signature, weights_only must refuse it
    buf = io.BytesIO()
    torch.save(payload, buf)
    data = buf.getvalue()
    header = {"format": POLICY_FORMAT, "version": 2, "bytes": len(data), "sha256": hashlib.sha256(data).hexdigest()}
    forged = tmp_path / "forged.pt"
    forged.write_bytes(MAGIC + json.dumps(header, separators=(",", ":"), sort_keys=True).encode() + b"\n" + data)
    return zipped, raw, forged


def test_hostile_policy_and_checkpoint_files_are_refused_and_never_run(tmp_path, capsys):
    marker = tmp_path / "pwned"
    for path in _hostile_files(tmp_path, marker):
        assert evaluate.main(["--policy", str(path), "--episodes", "2"]) == 2
        _one_line_error(capsys, str(path))
        run = tmp_path / f"run-{path.stem}"
        run.mkdir()
        (run / "config.yaml").write_text(yaml.safe_dump({"algo": "sac", "agent": {"hidden": [16]}}))
        (run / "checkpoint.pt").write_bytes(path.read_bytes().replace(POLICY_FORMAT.encode(), b"softland-checkpoint"))
        assert train.main(["--resume", str(run), "--no-progress"]) == 2
        _one_line_error(capsys, "checkpoint.pt")
        assert not marker.exists()
    # the hostile file really is hostile: plain unpickling creates the file
    pickle.loads((tmp_path / "raw.pt").read_bytes())
    assert marker.exists()


def test_a_flipped_byte_anywhere_is_reported_as_corrupt(tmp_path):
    from softland.agents import SACConfig, make_agent

    agent = make_agent("sac", 4, 2, SACConfig(hidden=(8,)), seed=0)
    path = tmp_path / "policy.pt"
    save_policy(agent.actor, "sac", SACConfig(hidden=(8,)), 4, 2, None, "Pendulum-v1", path)
    good = path.read_bytes()
    header_end = good.index(b"\n", len(MAGIC)) + 1
    offsets = list(range(header_end)) + list(range(header_end, len(good), 7)) + [len(good) - 1]
    for i in offsets:
        bad = bytearray(good)
        bad[i] ^= 0xFF
        path.write_bytes(bytes(bad))
        with pytest.raises(CheckpointError):
            load_policy(path)
    path.write_bytes(good)
    assert load_policy(path).obs_dim == 4
    assert len(offsets) > 200


def test_run_files_keep_numpy_state_as_data(tmp_path):
    rng = np.random.default_rng(7)
    state = {"rng": rng.bit_generator.state, "obs": np.asfortranarray(rng.random((3, 2))), "flags": np.array([True, False]),
             "n": np.int64(5), "steps": (1, 2.5, None)}
    save_file(tmp_path / "f.pt", "softland-checkpoint", state)
    back = load_file(tmp_path / "f.pt", "softland-checkpoint")
    assert back["rng"] == state["rng"] and back["n"] == 5 and back["steps"] == (1, 2.5, None)
    np.testing.assert_array_equal(back["obs"], state["obs"])
    assert back["flags"].dtype == bool
    with pytest.raises(CheckpointError, match="not a softland softland-policy file|'softland-checkpoint' file"):
        load_file(tmp_path / "f.pt", POLICY_FORMAT)


def test_committed_policies_are_in_the_safe_format():
    for path in sorted((ROOT / "results" / "policies").glob("*.pt")):
        assert path.read_bytes().startswith(MAGIC), path
        load_policy(path)


# ----------------------------------------------------------------------------- 2. concurrent runs
def _hold_lock_in_another_process(directory):
    code = ("import sys, time; from softland.rundir import DirectoryLock; "
            f"DirectoryLock({str(directory)!r}).acquire(); print('held', flush=True); time.sleep(120)")
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "held"
    return proc


def test_a_run_directory_held_by_a_live_process_is_refused_and_freed_by_kill_9(tmp_path, capsys):
    run = tmp_path / "run"
    holder = _hold_lock_in_another_process(run)
    try:
        assert train.main(["--algo", "sac", "--steps", "200", "--run-dir", str(run), *TINY]) == 2
        _one_line_error(capsys, "in use by another process", f"pid {holder.pid}")
        assert not (run / "config.yaml").exists()
    finally:
        holder.send_signal(signal.SIGKILL)
        holder.wait()
    with DirectoryLock(run):  # the kernel dropped the dead process's lock: nothing stale is left
        with DirectoryLock(run):  # and within one process the lock is re-entrant
            pass
    assert train.main(["--algo", "sac", "--steps", "200", "--run-dir", str(run), *TINY]) == 0


def _tiny_study(tmp_path, name):
    trials = [{"name": "sac", "config": str(ROOT / "experiments" / "sac.yaml")}]
    study = {"name": name, "seeds": [0], "workers": 1, "runs_dir": str(tmp_path / name / "runs"),
             "results_dir": str(tmp_path / name / "results"), "eval_episodes": 4,
             "tracking_scenario": str(ROOT / "experiments" / "scenarios" / "velocity_tracking.yaml"),
             "trials": trials + [{"name": "baseline", "controller": "baseline"}],
             "overrides": ["train.total_steps=200", "train.warmup_steps=100", "train.eval_every=0", "train.checkpoint_every=0",
                           "agent.hidden=[16]", "agent.batch_size=16"]}
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(study))
    return path


def _records(results):
    out = {}
    for rec in sorted((results / "trials").iterdir()):
        result = json.loads((rec / "result.json").read_text())["result"]
        episodes = (rec / "episodes.csv").read_text() if (rec / "episodes.csv").exists() else None
        out[rec.name] = (result["table5"], episodes)
    return out


def test_two_study_processes_on_one_study_write_the_records_one_process_writes(tmp_path):
    alone = _tiny_study(tmp_path, "alone")
    study, base = load_study(alone)
    for spec in plan_trials(study, base):  # its records (no report): what each of the local executor's workers runs, here
        run_trial(spec)
    shared = _tiny_study(tmp_path, "shared")
    cmd = [sys.executable, "-m", "softland.experiments", str(shared), "--no-progress"]
    procs = [subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for _ in range(2)]
    outs = [p.communicate(timeout=300) for p in procs]
    assert [p.returncode for p in procs] == [0, 0], outs
    expected = _records(tmp_path / "alone" / "results")
    assert len(expected) == 2
    assert _records(tmp_path / "shared" / "results") == expected
    for rec in (tmp_path / "shared" / "results" / "trials").glob("*/episodes.csv"):
        steps = [int(line.split(",")[0]) for line in rec.read_text().splitlines()[1:]]
        assert steps == sorted(steps) and len(set(steps)) == len(steps)


# ----------------------------------------------------------------------------- 3. bad values
@pytest.mark.parametrize(
    "args, key",
    [
        (["--set", "env.lander.t_max=.inf"], "env.lander.t_max"),
        (["--set", "agent.actor_lr=.inf"], "agent.actor_lr"),
        (["--set", "agent.critic_lr=-.inf"], "agent.critic_lr"),
        (["--set", "env.initial.position_low=[0, .inf, 300]"], "env.initial.position_low[1]"),
        (["--set", "env.lander.fuel_mass=0"], "env.lander.fuel_mass"),
        (["--set", "env.lander.wet_mass=10000"], "env.lander.t_max"),  # cannot hover
        (["--set", "env.lander.fuel_mass=1.0"], "env.lander.fuel_mass"),  # gone in the first 0.2 s at full thrust
        (["--set", "env.lander.size=[1e-300, 3, 1]"], "env.lander.size"),
        (["--set", "agent.hidden=[100000000]"], "agent.hidden"),
        (["--seed", "-1"], "train.seed"),
        (["--set", "train.eval_seed=-5"], "train.eval_seed"),
        (["--set", "train.selection={mode: best_eval, episodes: 0}", "--set", "train.eval_every=0"], "train.selection.mode"),
        (["--set", "train.selection.mode=fresh", "--set", "train.selection.episodes=10", "--set", "train.eval_every=0"], "train.selection.mode"),
        (["--env", "Nonexistent-v0"], "gym_env"),
    ],
)
def test_train_refuses_bad_values_before_any_work(tmp_path, capsys, args, key):
    run = tmp_path / "run"
    assert train.main(["--algo", "sac", "--run-dir", str(run), *args]) == 2
    _one_line_error(capsys, key)
    assert not run.exists()


def test_binary_and_non_utf8_config_files_are_named(tmp_path, capsys):
    for name, data in (("binary.yaml", bytes(range(256))), ("latin1.yaml", "algo: sac # café".encode("latin-1"))):
        path = tmp_path / name
        path.write_bytes(data)
        assert train.main(["--config", str(path), "--run-dir", str(tmp_path / "run")]) == 2
        _one_line_error(capsys, str(path))
    assert not (tmp_path / "run").exists()


def test_evaluate_and_study_refuse_bad_seeds_and_workers(tmp_path, capsys):
    with pytest.raises(SystemExit) as e:
        evaluate.main(["--controller", "baseline", "--seed", "-1"])
    assert e.value.code == 2 and "--seed" in capsys.readouterr().err
    for args in (["--seeds", "-1"], ["--workers", "-1"], ["--workers", "0"]):
        with pytest.raises(SystemExit) as e:
            experiments.main([str(ROOT / "experiments" / "paper.yaml"), "--report-only", *args])
        assert e.value.code == 2 and args[0] in capsys.readouterr().err


def test_a_policy_is_refused_on_a_scenario_of_another_observation_size(tmp_path, capsys):
    policy = ROOT / "results" / "policies" / "sac-tuned_seed0.pt"  # position and fuel in its observation: 20 values
    assert evaluate.main(["--policy", str(policy), "--scenario", str(ROOT / "experiments" / "scenarios" / "paper.yaml")]) == 2
    _one_line_error(capsys, "20 observations", "16 observations")
    from softland.agents import SACConfig, make_agent

    gym_policy = tmp_path / "pendulum.pt"
    save_policy(make_agent("sac", 3, 1, SACConfig(hidden=(8,)), 0).actor, "sac", SACConfig(hidden=(8,)), 3, 1, None, "Pendulum-v1", gym_policy)
    assert evaluate.main(["--policy", str(gym_policy), "--scenario", str(ROOT / "experiments" / "scenarios" / "paper.yaml")]) == 2
    _one_line_error(capsys, "Pendulum-v1", "--scenario")
    assert evaluate.main(["--policy", str(gym_policy), "--episodes", "1"]) == 0  # flown on its own env
    assert "on Pendulum-v1" in capsys.readouterr().out

    import dataclasses

    from softland.config import to_dict
    from softland.scenario import load_scenario

    paper = load_scenario()
    remembering = dataclasses.replace(paper, observation=dataclasses.replace(paper.observation, previous_action=True))
    flagged = tmp_path / "flagged.yaml"  # the same size (22), another meaning
    flagged.write_text(yaml.safe_dump(to_dict(dataclasses.replace(paper, observation=dataclasses.replace(paper.observation, failure=True)))))
    policy = tmp_path / "remembering.pt"
    save_policy(make_agent("sac", 22, 6, SACConfig(hidden=(8,)), 0).actor, "sac", SACConfig(hidden=(8,)), 22, 6, remembering, None, policy)
    assert evaluate.main(["--policy", str(policy), "--episodes", "1"]) == 0
    capsys.readouterr()
    assert evaluate.main(["--policy", str(policy), "--scenario", str(flagged), "--episodes", "1"]) == 2
    _one_line_error(capsys, "trained observing previous_action", "has failure")


# ----------------------------------------------------------------------------- 4. resume and run directories
def test_resume_refuses_changed_train_values_and_records_a_longer_run(tmp_path, capsys):
    run = tmp_path / "run"
    assert train.main(["--algo", "sac", "--steps", "300", "--run-dir", str(run), *TINY]) == 0
    capsys.readouterr()
    assert train.main(["--resume", str(run), "--set", "train.n_step=3", "--no-progress"]) == 2
    _one_line_error(capsys, "train.n_step", "1", "3")
    assert yaml.safe_load((run / "config.yaml").read_text())["train"]["n_step"] == 1
    assert train.main(["--resume", str(run), "--steps", "500", "--no-progress"]) == 0
    assert "from step 300 of 500" in capsys.readouterr().out
    assert yaml.safe_load((run / "config.yaml").read_text())["train"]["total_steps"] == 500
    assert (run / "resume.log").read_text().splitlines() == ["step 300: resumed (train.total_steps: 300 -> 500)"]


class _CtrlCAt(Hook):
    """Sends this process a real SIGINT after the env step that reaches ``step``."""

    def __init__(self, step):
        self.step = step

    def on_step(self, trainer):
        if trainer.step == self.step:
            os.kill(os.getpid(), signal.SIGINT)


def test_an_interrupted_run_leaves_a_policy_that_evaluates(tmp_path, capsys):
    trainer = Trainer(_cfg(1000), tmp_path, progress=False, hooks=[_CtrlCAt(400)])
    summary = trainer.run()
    assert summary["finished"] is False and summary["step"] == 400
    assert not (tmp_path / "summary.json").exists()
    assert evaluate.main(["--policy", str(tmp_path), "--episodes", "3"]) == 0
    assert "3 episodes" in capsys.readouterr().out


def test_a_fresh_run_never_overwrites_a_directory_holding_run_files(tmp_path):
    for name in ("policy.pt", "episodes.csv"):
        run = tmp_path / name
        run.mkdir()
        (run / name).write_text("precious")
        with pytest.raises(CheckpointError, match=name):
            Trainer(_cfg(), run, progress=False)
        assert (run / name).read_text() == "precious"


def test_partial_last_csv_rows_are_dropped_on_resume(tmp_path):
    Trainer(_cfg(800), tmp_path / "straight", progress=False).run()
    Trainer(_cfg(400), tmp_path / "split", progress=False).run()
    for name, partial in (("episodes.csv", "3"), ("evals.csv", "1,0.5")):  # a kill -9 in the middle of a row
        with open(tmp_path / "split" / name, "a") as f:
            f.write(partial)
    Trainer(_cfg(800), tmp_path / "split", resume=True, progress=False).run()
    for name in ("episodes.csv", "evals.csv"):
        assert (tmp_path / "split" / name).read_text() == (tmp_path / "straight" / name).read_text()


def test_sigint_during_the_final_choice_stops_and_a_resume_chooses_the_same(tmp_path, monkeypatch):
    from softland.tasks import LanderTask

    cfg = _cfg(600, eval_every=200, eval_episodes=3, selection={"mode": "fresh", "episodes": 5})
    straight = Trainer(cfg, tmp_path / "straight", progress=False).run()
    evaluate = LanderTask.evaluate

    def interrupt_the_choice(self, policy, episodes, seed):
        if episodes == cfg.train.selection.episodes:
            os.kill(os.getpid(), signal.SIGINT)
        return evaluate(self, policy, episodes, seed)

    monkeypatch.setattr(LanderTask, "evaluate", interrupt_the_choice)
    stopped = Trainer(cfg, tmp_path / "split", progress=False).run()
    assert stopped["finished"] is False and not (tmp_path / "split" / "summary.json").exists()
    assert (tmp_path / "split" / "policy.pt").exists()
    monkeypatch.setattr(LanderTask, "evaluate", evaluate)
    resumed = Trainer(cfg, tmp_path / "split", resume=True, progress=False).run()
    assert resumed["finished"] and resumed["policy_step"] == straight["policy_step"]
    assert (tmp_path / "split" / "selection.csv").read_text() == (tmp_path / "straight" / "selection.csv").read_text()


def test_a_full_disk_gives_one_line_and_loses_nothing(tmp_path, capsys, monkeypatch):
    import errno

    from softland import checkpoint

    run = tmp_path / "run"
    assert train.main(["--algo", "sac", "--steps", "300", "--run-dir", str(run), *TINY]) == 0
    before = (run / "checkpoint.pt").read_bytes()

    real = os.fsync

    def full(fd):  # the disk fills up as the checkpoint's temporary file is flushed
        if "checkpoint.pt" in os.readlink(f"/proc/self/fd/{fd}"):
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        real(fd)

    monkeypatch.setattr(checkpoint.os, "fsync", full)
    capsys.readouterr()
    assert train.main(["--resume", str(run), "--steps", "400", "--no-progress"]) == 1
    _one_line_error(capsys, "cannot write", "checkpoint.pt", "No space left on device")
    assert (run / "checkpoint.pt").read_bytes() == before
    assert not list(run.glob("*.tmp"))
    assert load_file(run / "checkpoint.pt", "softland-checkpoint")["trainer"]["step"] == 300


def test_busy_directory_error_names_the_owner(tmp_path):
    holder = _hold_lock_in_another_process(tmp_path)
    try:
        t0 = time.perf_counter()
        with pytest.raises(DirectoryBusy, match=str(holder.pid)):
            DirectoryLock(tmp_path).acquire()
        assert time.perf_counter() - t0 < 5  # refused at once, not waited for
    finally:
        holder.kill()
        holder.wait()


def test_a_report_of_a_study_with_no_records_is_one_line_and_writes_nothing(tmp_path, capsys):
    study = yaml.safe_load((ROOT / "experiments" / "paper.yaml").read_text())
    study["results_dir"] = str(tmp_path / "results")
    exp = tmp_path / "experiments"
    shutil.copytree(ROOT / "experiments", exp)
    (exp / "paper.yaml").write_text(yaml.safe_dump(study))
    assert experiments.main([str(exp / "paper.yaml"), "--report-only"]) == 2
    _one_line_error(capsys, str(tmp_path / "results"))
    assert not (tmp_path / "results" / "report.md").exists()
