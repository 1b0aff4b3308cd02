"""Short runs say what they do: a --steps inside the warm-up scales it, a finished run's resume has
nothing to do, and default run directories name their env."""

from softland import train
from softland.config import read_yaml

TINY = ["--set", "agent.hidden=[16]", "--set", "agent.batch_size=16", "--set", "train.eval_every=0", "--no-progress"]


def test_steps_inside_the_warm_up_scale_it_and_say_so_and_a_finished_resume_has_nothing_to_do(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert train.main(["--algo", "sac", "--paper", "--steps", "400", *TINY]) == 0
    out = capsys.readouterr()
    run = tmp_path / "runs" / "sac-seed0"  # the config in the name (sac.yaml): a Pendulum run or another config beside it does not collide
    warmup = read_yaml(run / "config.yaml")["train"]["warmup_steps"]
    assert 1 <= warmup < 400 and "--steps 400 is within the warm-up" in out.err and f"the warm-up is {warmup} here" in out.err
    assert train.main(["--resume", str(run), "--no-progress"]) == 0
    assert "finished at step 400: nothing to do (pass --steps above 400" in capsys.readouterr().out


def test_a_config_whose_run_is_all_warm_up_is_warned_about(tmp_path, capsys):
    assert train.main(["--algo", "sac", "--paper", "--set", "train.total_steps=50", "--set", "train.warmup_steps=100",
                       "--run-dir", str(tmp_path / "run"), *TINY]) == 0
    assert "no update will be made" in capsys.readouterr().err


def test_a_run_stopped_in_its_last_step_is_finished_by_its_resume(tmp_path, capsys):
    from softland.hooks import Hook
    from softland.runconfig import from_mapping
    from softland.trainer import Trainer

    class StopAtTheEnd(Hook):
        def on_step(self, trainer):
            if trainer.step >= 40:
                trainer.request_stop()

    cfg = from_mapping({"algo": "sac", "agent": {"hidden": [8], "batch_size": 8},
                        "train": {"total_steps": 40, "warmup_steps": 20, "eval_every": 0, "checkpoint_every": 0}})
    assert not Trainer(cfg, tmp_path / "run", progress=False, hooks=[StopAtTheEnd()]).run()["finished"]
    assert (tmp_path / "run" / "policy.pt").exists() and not (tmp_path / "run" / "summary.json").exists()
    assert train.main(["--resume", str(tmp_path / "run"), "--no-progress"]) == 0
    assert "nothing to do" not in capsys.readouterr().out and (tmp_path / "run" / "summary.json").exists()


def test_a_finished_run_of_many_landers_past_its_total_has_nothing_to_do_on_resume(tmp_path, capsys):
    """Eight landers a step end a 410-step run at step 416: its resume has nothing to do, and is not
    refused for a total below the run's step (which only a lower --steps asks for)."""
    run = tmp_path / "run"
    assert train.main(["--algo", "sac", "--paper", "--steps", "410", "--num-envs", "8", "--run-dir", str(run), *TINY]) == 0
    capsys.readouterr()
    assert train.main(["--resume", str(run), "--no-progress"]) == 0
    assert "finished at step 416: nothing to do (pass --steps above 416" in capsys.readouterr().out
    assert train.main(["--resume", str(run), "--steps", "400", "--no-progress"]) == 2
    assert "400 is below the run's step 416" in capsys.readouterr().err


def test_a_default_run_directory_holding_another_scenarios_run_is_not_offered_for_resume(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for folder, t_final in (("a", 50.0), ("b", 60.0)):  # two users' configs of one file name, other landers
        (tmp_path / folder).mkdir()
        (tmp_path / folder / "mine.yaml").write_text(f"algo: sac\nenv: {{sim: {{t_final: {t_final}}}}}\n")
    assert train.main(["--config", "a/mine.yaml", "--steps", "60", *TINY]) == 0
    capsys.readouterr()
    assert train.main(["--config", "b/mine.yaml", "--steps", "60", *TINY]) == 2
    err = capsys.readouterr().err
    assert "runs/mine-seed0 already holds" in err and "another algorithm, agent or scenario" in err and "--resume" not in err
    assert train.main(["--config", "a/mine.yaml", "--steps", "60", *TINY]) == 2  # the same config's run: resume is the way
    assert "continue it with python -m softland.train --resume" in capsys.readouterr().err
