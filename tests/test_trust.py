"""The adversarial pass of issue 30: each defect it found, refused in one line before any work or
handled, and never a user's file deleted."""

import json
import os
import shutil
from pathlib import Path

import pytest
import yaml

from softland import experiments
from softland.checkpoint import write_json
from softland.config import ConfigError, apply_overrides, read_yaml
from softland.rundir import clear_run_files

ROOT = Path(__file__).resolve().parent.parent


def _one_line_error(capsys, *needles):
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("error:") and "Traceback" not in err, err
    for n in needles:
        assert n in err, (n, err)


def _study(tmp_path, trials, **keys) -> Path:
    exp = tmp_path / "experiments"
    shutil.copytree(ROOT / "experiments", exp)
    study = {"name": "s", "trials": trials, "seeds": [0], "workers": 1, "runs_dir": str(tmp_path / "runs"),
             "results_dir": str(tmp_path / "results"), **keys}
    (exp / "s.yaml").write_text(yaml.safe_dump(study))
    return exp / "s.yaml"


@pytest.mark.parametrize("name", ["../../victim", "/abs/path", "a/b", "", ".", "..", ".hidden"])
def test_a_trial_name_that_is_no_plain_name_is_refused_and_deletes_nothing(tmp_path, capsys, name):
    victim = tmp_path / "victim"
    victim.mkdir()
    (victim / "thesis.tex").write_text("years of work")
    path = _study(tmp_path / "study", [{"name": name, "config": "sac.yaml", "overrides": ["train.total_steps=10"]}])
    assert experiments.main([str(path), "--no-progress"]) == 2
    _one_line_error(capsys, "name", "plain name")
    assert (victim / "thesis.tex").read_text() == "years of work"


def test_a_sweep_name_that_is_no_plain_name_is_refused(tmp_path):
    pytest.importorskip("ray")
    from softland.sweep import load_sweep

    base = (ROOT / "experiments" / "sweeps" / "sac-precision.yaml").read_text()
    for bad in ("../x", "a/b"):
        p = tmp_path / "s.yaml"
        data = yaml.safe_load(base)
        data["name"], data["base"] = bad, str(ROOT / "experiments" / "sac-precision.yaml")
        p.write_text(yaml.safe_dump(data))
        with pytest.raises(ConfigError, match="name: must be a plain name"):
            load_sweep(p)


def test_clearing_a_run_directory_removes_only_what_runs_write(tmp_path):
    run = tmp_path / "run"
    (run / "tb").mkdir(parents=True)
    for name in ("episodes.csv", "progress.json", "checkpoint.pt.abc123.tmp", ".lock"):
        (run / name).write_text("x")
    (run / "thesis.tex").write_text("mine")
    (run / "data").mkdir()
    (run / "data" / "raw.csv").write_text("mine")
    outside = tmp_path / "elsewhere"
    outside.mkdir()
    (outside / "keep.txt").write_text("mine")
    (run / "candidates").symlink_to(outside, target_is_directory=True)  # a link named as a run folder is not followed
    left = clear_run_files(run)
    assert sorted(p.name for p in run.iterdir()) == [".lock", "candidates", "data", "thesis.tex"]
    assert {p.name for p in left} == {"candidates", "data", "thesis.tex"} and (outside / "keep.txt").exists()


def test_every_file_a_run_writes_is_one_softland_may_clear(tmp_path):
    from softland.runconfig import from_mapping
    from softland.rundir import written_by_a_run
    from softland.trainer import Trainer

    cfg = from_mapping({"algo": "sac", "agent": {"hidden": [8], "batch_size": 8},
                        "train": {"total_steps": 60, "warmup_steps": 20, "eval_every": 30, "eval_episodes": 2, "checkpoint_every": 30,
                                  "selection": {"mode": "best_eval"}}})
    Trainer(cfg, tmp_path / "run", progress=False).run()
    entries = list((tmp_path / "run").iterdir())
    assert len(entries) >= 6 and all(written_by_a_run(p) for p in entries), [p.name for p in entries if not written_by_a_run(p)]


def test_a_study_evaluating_one_or_two_landers_reports(tmp_path, capsys):
    pytest.importorskip("cvxpy")
    pytest.importorskip("matplotlib")
    for n in (1, 2):
        path = _study(tmp_path / str(n), [{"name": "baseline", "controller": "baseline"}], eval_episodes=n)
        assert experiments.main([str(path), "--no-progress"]) == 0
        assert (tmp_path / str(n) / "results" / "report.md").exists()
        record = json.loads((tmp_path / str(n) / "results" / "trials" / "baseline-seed0" / "result.json").read_text())["result"]
        assert record["table5"]["kernel"] in ("python", "numba")  # what flew the landings
        assert experiments.main([str(path), "--report-only", "--no-progress"]) == 0


def test_a_study_record_of_other_landers_or_of_impossible_counts_is_refused_in_one_line(tmp_path, capsys):
    """Item 3: a trial record keeps its inputs (config, scenario, Table 5 landers) beside its result,
    and is refused, never reused, when the study asks for other landers or when it is implausible."""
    pytest.importorskip("matplotlib")
    path = _study(tmp_path, [{"name": "baseline", "controller": "baseline"}], eval_episodes=3, eval_seed=5)
    assert experiments.main([str(path), "--no-progress"]) == 0
    record = tmp_path / "results" / "trials" / "baseline-seed0" / "result.json"
    stored = json.loads(record.read_text())
    assert stored["inputs"]["eval_episodes"] == 3 and stored["inputs"]["eval_seed"] == 5
    capsys.readouterr()
    for keys, why in (({"eval_episodes": 3, "eval_seed": 6}, "eval_seed: 5 -> 6"), ({"eval_episodes": 4, "eval_seed": 5}, "eval_episodes: 3 -> 4")):
        other = path.with_name("other.yaml")
        other.write_text(yaml.safe_dump({**yaml.safe_load(path.read_text()), **keys}))
        assert experiments.main([str(other), "--report-only", "--no-progress"]) == 2
        err = capsys.readouterr().err.strip()
        assert why in err and len(err.splitlines()) == 1
    # a record from before a key existed answers for that key's default, and for nothing else
    older = json.loads(json.dumps(stored))
    del older["inputs"]["scenario"]["reward"]["landing_error"]
    record.write_text(json.dumps(older))
    assert experiments.main([str(path), "--report-only", "--no-progress"]) == 0
    other.write_text(yaml.safe_dump({**yaml.safe_load(path.read_text()), "overrides": ["env.reward.landing_error=-1.0"]}))
    capsys.readouterr()
    assert experiments.main([str(other), "--report-only", "--no-progress"]) == 2
    assert "reward.landing_error: 0.0 -> -1.0" in capsys.readouterr().err
    for damage in ("landed", "name", "unknown field"):
        bad = json.loads(json.dumps(stored))
        if damage == "landed":
            bad["result"]["table5"]["outcomes"]["landed"] += 5
        elif damage == "name":
            bad["result"]["name"] = "lcvx"  # a copied record
        else:
            bad["result"]["flux"] = 1.0
        record.write_text(json.dumps(bad))
        assert experiments.main([str(path), "--no-progress"]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and ("implausible" in err or "not a trial record this softland reads" in err), err
        assert json.loads(record.read_text()) == bad  # refused, not overwritten


# ----------------------------------------------------------------------------- YAML
def test_yaml_aliases_are_refused_in_one_line_before_any_expansion(tmp_path, capsys):
    from softland import train

    bomb = "a: &a [x, x, x, x, x, x, x, x, x]\n" + "".join(
        f"{c}: &{c} [*{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}]\n" for p, c in zip("abcdefgh", "bcdefghi"))
    assert len(bomb) < 600
    path = tmp_path / "bomb.yaml"
    path.write_text(bomb)
    with pytest.raises(ConfigError, match="aliases"):
        read_yaml(path)
    assert train.main(["--config", str(path), "--run-dir", str(tmp_path / "run")]) == 2
    _one_line_error(capsys, "aliases", str(path))


def test_duplicated_keys_are_refused_and_off_stays_a_string(tmp_path):
    path = tmp_path / "c.yaml"
    path.write_text("algo: sac\nalgo: td3\n")
    with pytest.raises(ConfigError, match="given twice"):
        read_yaml(path)
    path.write_text("{[1, 2]: 3}\n")
    with pytest.raises(ConfigError, match="a key must be a plain value"):
        read_yaml(path)
    with pytest.raises(ConfigError, match="a key must be a plain value"):
        apply_overrides({}, ["a={[1]: 2}"])
    path.write_text("mode: off\nflag: true\nother: no\n")
    assert read_yaml(path) == {"mode": "off", "flag": True, "other": "no"}
    from softland.scenario import load_dispersions

    path.write_text("engine_out: {probability: 0.5, mode: off}\n")
    assert load_dispersions(path).engine_out.mode == "off"


# ----------------------------------------------------------------------------- sweeps
def _sweep(tmp_path, **keys) -> Path:
    data = yaml.safe_load((ROOT / "experiments" / "sweeps" / "sac-precision.yaml").read_text())
    data["base"] = str(ROOT / "experiments" / "sac-precision.yaml")
    for k, v in keys.items():
        data[k] = v
    p = tmp_path / "s.yaml"
    p.write_text(yaml.safe_dump(data))
    return p


@pytest.mark.parametrize("key", ["train.total_steps", "train.seed", "train.eval_every", "train.selection.mode"])
def test_a_sweep_refuses_the_keys_it_sets_itself(tmp_path, key):
    pytest.importorskip("ray")
    from softland.sweep import load_sweep

    with pytest.raises(ConfigError, match=f"space.{key}: is set by the sweep itself"):
        load_sweep(_sweep(tmp_path, space={key: {"choice": [1, 2]}}))


def test_a_sweep_refuses_a_negative_validation_seed_and_fractions_for_an_integer_key(tmp_path):
    pytest.importorskip("ray")
    from softland.sweep import load_sweep

    with pytest.raises(ConfigError, match="validation.seed: must be in"):
        load_sweep(_sweep(tmp_path, validation={"episodes": 10, "seed": -1}))
    with pytest.raises(ConfigError, match="space.agent.batch_size.uniform: draws fractions"):
        load_sweep(_sweep(tmp_path, space={"agent.batch_size": {"uniform": [64, 256]}}))


def test_a_sweep_whose_trials_all_failed_exits_non_zero(tmp_path):
    pytest.importorskip("ray")
    from softland import sweep

    class Failed:
        metrics_dataframe, metrics, error, path = None, {}, RuntimeError("x"), "p"
        config = {"agent.actor_lr": 1e-3, "agent.critic_lr": 1e-3, "agent.alpha": 0.1, "agent.batch_size": 64, "train.n_step": 1,
                  "env.observation.plan_error_scale": 3.0}

    cfg, base = sweep.load_sweep(_sweep(tmp_path))
    with pytest.raises(RuntimeError, match="every trial of sweep .* failed"):
        sweep.write_outputs(cfg, base, [Failed(), Failed()], tmp_path)
    assert not list(tmp_path.glob("*-best.yaml"))


# ----------------------------------------------------------------------------- writes
def test_an_atomic_write_never_follows_a_link_planted_at_a_temporary_name(tmp_path):
    target = tmp_path / "victim.txt"
    target.write_text("mine")
    for name in (f"out.json.{os.getpid()}.tmp", "out.json.tmp"):
        (tmp_path / name).symlink_to(target)
    write_json(tmp_path / "out.json", {"a": 1})
    assert target.read_text() == "mine" and read_yaml(tmp_path / "out.json") == {"a": 1}


def test_an_override_that_empties_a_section_is_refused():
    with pytest.raises(ConfigError, match="agent: is a section"):
        apply_overrides({"agent": {"lr": 1.0}}, ["agent="])


# ----------------------------------------------------------------------------- refused before any work
def test_an_engine_out_time_past_the_episode_is_refused():
    import dataclasses

    from softland.scenario import DispersionConfig, EngineOutConfig, load_scenario

    late = DispersionConfig(engine_out=EngineOutConfig(probability=1.0, time=(10.0, 60.0)))
    with pytest.raises(ConfigError, match="dispersions.engine_out.time: reaches 60.0 s, past the episode's end"):
        dataclasses.replace(load_scenario(), dispersions=late)


def test_resume_refuses_other_configs_and_a_total_below_its_step(tmp_path, capsys):
    from softland import train

    tiny = ["--set", "agent.hidden=[8]", "--set", "agent.batch_size=8", "--set", "train.warmup_steps=20", "--set", "train.eval_every=0",
            "--no-progress"]
    run = tmp_path / "run"
    assert train.main(["--algo", "sac", "--paper", "--steps", "60", "--run-dir", str(run), *tiny]) == 0
    capsys.readouterr()
    for extra in (["--config", "x.yaml"], ["--algo", "td3"], ["--run-dir", str(tmp_path / "other")]):
        with pytest.raises(SystemExit):
            train.main(["--resume", str(run), *extra])
        assert "--resume continues the run's own config.yaml" in capsys.readouterr().err
    before = (run / "config.yaml").read_text()
    assert train.main(["--resume", str(run), "--steps", "30", "--no-progress"]) == 2
    _one_line_error(capsys, "train.total_steps", "below the run's step 60")
    assert (run / "config.yaml").read_text() == before and not (run / "resume.log").exists()  # nothing of the run rewritten


def test_a_buffer_that_would_not_fit_is_refused_however_short_the_run(tmp_path):
    from softland.runconfig import from_mapping
    from softland.trainer import Trainer

    cfg = from_mapping({"algo": "sac", "train": {"total_steps": 10, "buffer_size": 10**9}})
    with pytest.raises(ConfigError, match="train.buffer_size"):
        Trainer(cfg, tmp_path / "run", progress=False)


def test_evaluate_refuses_a_json_it_could_not_write_or_that_is_its_policy_before_flying(tmp_path, capsys):
    from softland import evaluate

    policy = ROOT / "results" / "policies" / "sac-tuned_seed0.pt"
    copy = tmp_path / "p.pt"
    copy.write_bytes(policy.read_bytes())
    assert evaluate.main(["--policy", str(copy), "--episodes", "100000", "--json", str(copy)]) == 2
    _one_line_error(capsys, "--json", "is also an input")
    assert copy.read_bytes() == policy.read_bytes()
    run = tmp_path / "run"
    run.mkdir()
    (run / "policy.pt").write_bytes(policy.read_bytes())
    assert evaluate.main(["--policy", str(run), "--episodes", "100000", "--json", str(run / "policy.pt")]) == 2  # a run directory's policy
    _one_line_error(capsys, "--json", "is also an input")
    blocked = tmp_path / "file"
    blocked.write_text("")
    assert evaluate.main(["--controller", "baseline", "--episodes", "100000", "--json", str(blocked / "out.json")]) == 2
    _one_line_error(capsys, "--json", "not a writable directory")


def test_a_study_refuses_a_results_dir_it_could_not_write_before_training(tmp_path, capsys):
    blocked = tmp_path / "file"
    blocked.write_text("")
    path = _study(tmp_path, [{"name": "sac", "config": "sac.yaml"}], results_dir=str(blocked / "results"))
    assert experiments.main([str(path), "--no-progress"]) == 2
    _one_line_error(capsys, "results_dir", "not a writable directory")


@pytest.mark.parametrize("program", ["softland.evaluate", "softland.experiments"])
def test_ctrl_c_ends_a_program_in_one_line(tmp_path, program):
    import signal
    import subprocess
    import sys
    import time

    args = {"softland.evaluate": ["--controller", "baseline", "--episodes", "200000"],
            "softland.experiments": [str(_study(tmp_path, [{"name": "sac", "config": "sac.yaml"}])), "--no-progress"]}[program]
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    proc = subprocess.Popen([sys.executable, "-m", program, *args], cwd=tmp_path, stderr=subprocess.PIPE, stdout=subprocess.DEVNULL,
                            text=True, env=env, start_new_session=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))  # a shell's background job ignores it

    def working() -> bool:  # past its imports and into its work: the study's trial is training, the evaluation has flown a while
        if program == "softland.experiments":
            return (tmp_path / "runs" / "sac-seed0" / "episodes.csv").exists()
        ticks = int(Path(f"/proc/{proc.pid}/stat").read_text().rsplit(")", 1)[1].split()[11])
        return ticks / os.sysconf("SC_CLK_TCK") > 6.0

    deadline = time.monotonic() + 120
    while not working() and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.5)
    os.killpg(proc.pid, signal.SIGINT)  # as a terminal's Ctrl-C: to the program and its workers
    _, err = proc.communicate(timeout=120)
    assert "Traceback" not in err and "interrupted" in err, err
    assert proc.returncode == 130


# ----------------------------------------------------------------------------- run files
def test_a_foreign_file_is_refused_without_being_read(tmp_path):
    import subprocess
    import sys

    big = tmp_path / "big.pt"
    with open(big, "wb") as f:  # 2 GB, sparse: reading it whole would take 2 GB of memory
        f.write(b"PK\x03\x04")
        f.truncate(2 * 2**30)
    code = ("import resource, sys; from softland.checkpoint import load_file, CheckpointError\n"
            "before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss\n"
            f"try: load_file({str(big)!r}, 'softland-policy')\n"
            "except CheckpointError as e: print(e)\n"
            "print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=60).stdout.splitlines()
    assert "not a softland softland-policy file" in out[0]
    assert int(out[1]) < 100_000  # kB: the file was not read


def test_a_policy_file_asking_for_a_huge_network_is_refused_before_building_it(tmp_path):
    from softland.checkpoint import CheckpointError, save_file
    from softland.policy import POLICY_FORMAT, load_policy

    path = tmp_path / "p.pt"
    save_file(path, POLICY_FORMAT, {"algo": "sac", "agent": {"hidden": [8192] * 8}, "obs_dim": 16, "act_dim": 6, "scenario": None,
                                    "gym_env": None, "actor": {}})
    assert path.stat().st_size < 10_000
    with pytest.raises(CheckpointError, match="do not match its agent config"):
        load_policy(path)


def _tiny_run(tmp_path, steps=60, **train):
    from softland.runconfig import from_mapping
    from softland.trainer import Trainer

    cfg = from_mapping({"algo": "sac", "agent": {"hidden": [8], "batch_size": 8},
                        "train": {"total_steps": steps, "warmup_steps": 20, "eval_every": 0, "checkpoint_every": 0, **train}})
    return Trainer(cfg, tmp_path / "run", progress=False)


def test_a_checkpoint_of_the_right_header_and_the_wrong_structure_is_refused_in_one_line(tmp_path, capsys):
    from softland import train
    from softland.checkpoint import load_file, save_file

    _tiny_run(tmp_path).run()
    path = tmp_path / "run" / "checkpoint.pt"
    ck = load_file(path, "softland-checkpoint")
    for broken in ({**ck, "agent": {"actor": 3}}, {**ck, "trainer": {}}, {**ck, "buffer": []}):
        save_file(path, "softland-checkpoint", broken)
        assert train.main(["--resume", str(tmp_path / "run"), "--steps", "80", "--no-progress"]) == 2
        _one_line_error(capsys, "is not a checkpoint this run can resume")


def test_a_deleted_episodes_csv_comes_back_with_its_header_on_resume(tmp_path):
    import csv
    import dataclasses

    from softland.trainer import Trainer

    trainer = _tiny_run(tmp_path)
    trainer.run()
    (tmp_path / "run" / "episodes.csv").unlink()
    cfg = dataclasses.replace(trainer.cfg, train=dataclasses.replace(trainer.cfg.train, total_steps=400))
    with pytest.warns(UserWarning, match="episodes.csv is missing"):
        Trainer(cfg, tmp_path / "run", resume=True, progress=False).run()
    rows = list(csv.reader((tmp_path / "run" / "episodes.csv").open()))
    assert rows[0][:3] == ["step", "episode", "return"] and len(rows) > 1


@pytest.mark.parametrize("mode", ["last", "best_eval", "fresh"])
def test_a_run_stopped_before_its_first_evaluation_resumes_to_that_step(tmp_path, capsys, mode):
    from softland import train
    from softland.hooks import Hook
    from softland.runconfig import from_mapping
    from softland.trainer import Trainer

    class Stop(Hook):
        def on_step(self, trainer):
            if trainer.step >= 150:
                trainer.request_stop()

    selection = {"mode": mode, **({"episodes": 2} if mode == "fresh" else {})}
    cfg = from_mapping({"algo": "sac", "agent": {"hidden": [8], "batch_size": 8},
                        "train": {"total_steps": 1000, "warmup_steps": 100, "eval_every": 500, "eval_episodes": 2, "checkpoint_every": 0,
                                  "selection": selection}})
    summary = Trainer(cfg, tmp_path / "run", progress=False, hooks=[Stop()]).run()
    assert not summary["finished"]
    assert train.main(["--resume", str(tmp_path / "run"), "--steps", str(summary["step"]), "--no-progress"]) == 0
    assert (tmp_path / "run" / "policy.pt").exists()


def test_a_sweep_that_tune_handed_back_unfinished_counts_as_interrupted(tmp_path):
    pytest.importorskip("ray")
    from softland import sweep

    class Grid:
        def __init__(self, n, terminated, errors):
            self.n, self.num_terminated, self.num_errors = n, terminated, errors

        def __len__(self):
            return self.n

    cfg, _ = sweep.load_sweep(_sweep(tmp_path, trials=4))
    assert not sweep.interrupted(Grid(4, 3, 1), cfg)
    assert sweep.interrupted(Grid(4, 2, 1), cfg)  # one trial still running when Tune stopped
    assert sweep.interrupted(Grid(3, 3, 0), cfg)  # one never started


def test_an_export_refuses_to_overwrite_its_policy(tmp_path, capsys):
    from softland import export

    copy = tmp_path / "p.pt"
    copy.write_bytes((ROOT / "results" / "policies" / "sac-tuned_seed0.pt").read_bytes())
    before = copy.read_bytes()
    assert export.main([str(copy), "--format", "npz", "--out", str(tmp_path / "." / "p.pt")]) == 2
    _one_line_error(capsys, "--out", "is also an input")
    assert copy.read_bytes() == before


def test_a_fuel_bound_cache_that_cannot_be_written_costs_only_a_warning(tmp_path, capsys, monkeypatch):
    pytest.importorskip("cvxpy")
    from softland import evaluate

    blocked = tmp_path / "file"
    blocked.write_text("")
    monkeypatch.setenv("SOFTLAND_CACHE", str(blocked))  # no directory can be made below a file
    with pytest.warns(UserWarning, match="could not keep the fuel-bounds record"):
        assert evaluate.main(["--controller", "baseline", "--episodes", "2", "--fuel-bound"]) == 0
    assert "fuel" in capsys.readouterr().out


def test_a_ray_study_refuses_a_storage_it_could_not_write_before_starting(tmp_path, capsys):
    pytest.importorskip("ray")
    blocked = tmp_path / "file"
    blocked.write_text("")
    path = _study(tmp_path, [{"name": "sac", "config": "sac.yaml"}])
    assert experiments.main([str(path), "--executor", "ray", "--storage", str(blocked / "s"), "--no-progress"]) == 2
    _one_line_error(capsys, "--storage", "not a writable directory")


def test_visualize_writes_its_video_where_no_planted_link_is_followed(tmp_path):
    pytest.importorskip("imageio_ffmpeg")
    from softland import visualize

    victim = tmp_path / "victim.txt"
    victim.write_text("years of work")
    out = tmp_path / "landing.mp4"
    (tmp_path / f"landing.mp4.{os.getpid()}.tmp.mp4").symlink_to(victim)  # the temporary's name before: predictable
    assert visualize.main(["--controller", "baseline", "--seed", "3", "--out", str(out)]) == 0
    assert victim.read_text() == "years of work" and out.stat().st_size > 1000
    assert not list(tmp_path.glob(".landing.mp4.*"))  # the private directory it wrote in is gone
