"""Trainer: exact resume, checkpoints, policy files, CLI errors."""

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
import torch

from softland import train
from softland.checkpoint import CheckpointError, write_json
from softland.config import ConfigError, to_dict
from softland.policy import load_policy
from softland.runconfig import from_mapping, load_run_config
from softland.trainer import Trainer

ROOT = Path(__file__).resolve().parents[1]


def _cfg(algo="sac", steps=2000, **train_kw):
    return from_mapping(
        {
            "algo": algo,
            "agent": {"hidden": [32, 32], "batch_size": 32},
            "train": {"total_steps": steps, "warmup_steps": 300, "eval_every": 0, "checkpoint_every": 0, **train_kw},
            "env": {"wind": {"enabled": True}},
        }
    )


def _params(trainer):
    return [p.detach().clone() for m in trainer.agent.modules().values() for p in m.parameters()]


@pytest.mark.parametrize("algo, kw", [("sac", {}), ("td3", {}), ("sac", {"n_step": 3, "num_envs": 2})])
def test_resume_is_bitwise_exact(tmp_path, algo, kw):
    # the split falls mid-episode and 150 updates into learning: env, buffer, optimisers and RNGs all carry state
    straight = Trainer(_cfg(algo, 600, warmup_steps=150, **kw), tmp_path / "straight", progress=False)
    straight.run()
    first = Trainer(_cfg(algo, 300, warmup_steps=150, **kw), tmp_path / "split", progress=False)
    first.run()
    second = Trainer(_cfg(algo, 600, warmup_steps=150, **kw), tmp_path / "split", resume=True, progress=False)
    assert second.step == 300
    second.run()
    for a, b in zip(_params(straight), _params(second)):
        assert torch.equal(a, b)
    assert straight.episodes == second.episodes
    np.testing.assert_array_equal(straight.buffer.obs[:600], second.buffer.obs[:600])
    lines = (tmp_path / "split" / "episodes.csv").read_text().splitlines()
    assert lines == (tmp_path / "straight" / "episodes.csv").read_text().splitlines()


def test_run_dir_contents_and_policy_file(tmp_path):
    cfg = dataclasses.replace(_cfg("ddpg", 600), train=dataclasses.replace(_cfg().train, total_steps=600, eval_every=300, eval_episodes=3))
    Trainer(cfg, tmp_path, progress=False).run()
    for name in ("config.yaml", "checkpoint.pt", "policy.pt", "episodes.csv", "evals.csv", "summary.json"):
        assert (tmp_path / name).exists(), name
    assert list((tmp_path / "tb").iterdir())
    assert len((tmp_path / "evals.csv").read_text().splitlines()) == 3  # header + 2 evaluations
    policy = load_policy(tmp_path)
    a = policy(np.zeros((4, 16), dtype=np.float32))
    assert a.shape == (4, 6) and np.abs(a).max() <= 1.0
    assert policy.scenario == cfg.env
    assert json.loads((tmp_path / "summary.json").read_text())["finished"] is True


def test_best_eval_selection_delivers_the_best_evaluated_policy(tmp_path):
    cfg = _cfg("td3", 1500, eval_every=300, eval_episodes=4, selection={"mode": "best_eval"})
    trainer = Trainer(cfg, tmp_path, progress=False)
    summary = trainer.run()
    rows = [r.split(",") for r in (tmp_path / "evals.csv").read_text().splitlines()[1:]]
    scores = [((float(r[1]), float(r[2])), int(r[0])) for r in rows]
    assert len(scores) == 5
    best_score, best_step = max(scores)
    assert summary["policy_step"] == best_step
    tc = cfg.train

    def mean_return(name):
        return trainer.task.evaluate(load_policy(tmp_path / name), tc.eval_episodes, tc.eval_seed).mean_return

    assert mean_return("policy.pt") == pytest.approx(best_score[1], rel=1e-6)
    assert mean_return("policy_last.pt") == pytest.approx(scores[-1][0][1], rel=1e-6)
    with pytest.raises(ConfigError, match="selection.mode"):
        _cfg("td3", 100, selection={"mode": "best_eval"})


def test_fresh_selection_delivers_the_candidate_best_on_fresh_landers(tmp_path):
    cfg = _cfg("td3", 1500, eval_every=300, eval_episodes=4, selection={"mode": "fresh", "episodes": 6})
    trainer = Trainer(cfg, tmp_path, progress=False)
    summary = trainer.run()
    candidates = sorted((tmp_path / "candidates").glob("step*.pt"))
    assert [p.name for p in candidates] == [f"step{s:08d}.pt" for s in (300, 600, 900, 1200, 1500)]
    rows = [r.split(",") for r in (tmp_path / "selection.csv").read_text().splitlines()[1:]]
    scores = [((float(r[1]), float(r[2])), int(r[0])) for r in rows]
    best_score, best_step = max(scores)
    assert summary["policy_step"] == best_step
    tc = cfg.train
    # the selection landers are not the in-training evaluation's, and policy.pt is the chosen candidate
    chosen = load_policy(tmp_path / "policy.pt")
    fresh = trainer.task.evaluate(chosen, tc.selection.episodes, tc.eval_seed + 1).mean_return
    assert fresh == pytest.approx(best_score[1], rel=1e-6)
    same_as_eval = trainer.task.evaluate(chosen, tc.selection.episodes, tc.eval_seed).mean_return
    assert same_as_eval != pytest.approx(fresh, rel=1e-6)
    # a resume after the end selects again, from the same files, the same policy
    again = Trainer(cfg, tmp_path, resume=True, progress=False).run()
    assert again["policy_step"] == best_step
    with pytest.raises(ConfigError, match="selection.episodes"):
        _cfg("td3", 100, selection={"mode": "fresh"})
    with pytest.raises(ConfigError, match="selection.episodes"):
        _cfg("td3", 100, selection={"mode": "last", "episodes": 10})


def test_truncated_checkpoint_and_policy_give_clear_errors(tmp_path):
    Trainer(_cfg("sac", 400), tmp_path, progress=False).run()
    for name in ("checkpoint.pt", "policy.pt"):
        path = tmp_path / name
        data = path.read_bytes()
        path.write_bytes(data[: len(data) // 2])
    with pytest.raises(CheckpointError, match="truncated or corrupt"):
        load_policy(tmp_path / "policy.pt")
    with pytest.raises(CheckpointError, match="truncated or corrupt"):
        Trainer(_cfg("sac", 800), tmp_path, resume=True, progress=False)
    with pytest.raises(CheckpointError, match="does not exist"):
        load_policy(tmp_path / "nothing.pt")
    (tmp_path / "foreign.pt").write_bytes(b"hello")
    with pytest.raises(CheckpointError):
        load_policy(tmp_path / "foreign.pt")


def test_write_json_never_leaves_half_a_file(tmp_path):
    path = tmp_path / "new" / "summary.json"
    write_json(path, {"step": 1})
    with pytest.raises(TypeError):
        write_json(path, {"step": 2, "bad": object()})
    assert json.loads(path.read_text()) == {"step": 1}
    assert [p.name for p in path.parent.iterdir()] == ["summary.json"]


def test_resume_refuses_a_different_agent(tmp_path):
    Trainer(_cfg("sac", 400), tmp_path, progress=False).run()
    other = from_mapping({"algo": "sac", "agent": {"hidden": [32, 32], "batch_size": 64}, "train": {"total_steps": 800}})
    with pytest.raises(CheckpointError, match="different"):
        Trainer(other, tmp_path, resume=True, progress=False)


def test_init_from_starts_from_another_runs_agent_with_an_empty_buffer(tmp_path):
    """train.init_from: the fine-tuning run begins with the networks of the sibling run it names
    exactly, its "{seed}" is the run's seed, and a source that does not fit is refused in one
    line naming the key."""
    source = Trainer(_cfg("sac", 400), tmp_path / "src-seed0", progress=False)
    source.run()
    tuned = Trainer(_cfg("sac", 800, init_from="src-seed{seed}"), tmp_path / "tuned", progress=False)
    for a, b in zip(_params(source), _params(tuned)):
        assert torch.equal(a, b)
    assert len(tuned.buffer) == 0 and tuned.step == 0
    # this run's learning rates and fixed alpha, not the source's
    slower = from_mapping({**to_dict(_cfg("sac", 800, init_from="src-seed{seed}")), "agent": {**to_dict(_cfg().agent), "actor_lr": 1e-5,
                                                                                              "critic_lr": 2e-5, "alpha": 0.5}})
    fine = Trainer(slower, tmp_path / "slower", progress=False)
    assert {g["lr"] for g in fine.agent.optimizers()["actor_opt"].param_groups} == {1e-5}
    assert {g["lr"] for g in fine.agent.optimizers()["critic_opt"].param_groups} == {2e-5}
    assert abs(fine.agent.alpha - 0.5) < 1e-6 and fine.agent.updates == 0
    assert json.loads((tmp_path / "slower" / "init_from.json").read_text())["checkpoint"] == str((tmp_path / "src-seed0" / "checkpoint.pt").resolve())
    warm = Trainer(_cfg("sac", 200, init_from="src-seed{seed}"), tmp_path / "warm", progress=False)
    untouched = np.random.default_rng(warm.cfg.train.seed + 3).bit_generator.state
    warm.run()  # 200 steps, all warm-up: the inherited agent acts, nothing is drawn at random, nothing learns
    assert warm.rng.bit_generator.state == untouched and len(warm.buffer) == 200
    for a, b in zip(_params(source), _params(warm)):
        assert torch.equal(a, b)
    tuned.run()
    assert any(not torch.equal(a, b) for a, b in zip(_params(source), _params(tuned)))  # and it learns on from there
    for cfg, match in ((_cfg("sac", 800, init_from="nowhere"), "no checkpoint"), (_cfg("td3", 800, init_from="src-seed0"), "'sac' run"),
                       (dataclasses.replace(_cfg("sac", 800, init_from="src-seed0"), agent=dataclasses.replace(_cfg().agent, hidden=(16,))),
                        "does not fit")):
        with pytest.raises(ConfigError, match=match) as e:
            Trainer(cfg, tmp_path / "refused", progress=False)
        assert e.value.key == "train.init_from"
    assert not (tmp_path / "refused" / "config.yaml").exists()
    with pytest.raises(ConfigError, match="init_from"):
        _cfg("sac", 800, init_from="runs/{algo}")


def test_paper_configs_load_with_the_paper_tables():
    ddpg, td3, sac = (load_run_config(algo=a, paper=True) for a in ("ddpg", "td3", "sac"))
    assert (ddpg.agent.exploration_noise, ddpg.agent.polyak, ddpg.agent.actor_lr, ddpg.agent.critic_lr) == (0.02, 0.998, 1e-3, 5e-4)
    assert (td3.agent.exploration_noise, td3.agent.policy_noise, td3.agent.noise_clip, td3.agent.polyak) == (0.02, 0.02, 0.02, 0.995)
    assert (td3.agent.actor_lr, td3.agent.critic_lr) == (1e-3, 1e-3)
    assert (sac.agent.alpha, sac.agent.polyak, sac.agent.autotune, sac.agent.actor_lr, sac.agent.critic_lr) == (0.05, 0.995, False, 1e-3, 1e-3)
    assert ddpg.train.buffer_size == td3.train.buffer_size == sac.train.buffer_size == 1_000_000
    assert sac.agent.hidden == (200, 200, 200)
    assert sac.env.lander.wet_mass == 1700.0


def test_the_default_configs_are_the_tuned_rows_of_the_study():
    from softland.config import EXPERIMENTS_DIR
    from softland.study.config import load_study, plan_trials

    study, base = load_study(EXPERIMENTS_DIR / "paper.yaml")
    rows = {s.name: s for s in plan_trials(study, base) if s.seed == 0}
    for algo in ("ddpg", "td3", "sac"):
        default = load_run_config(algo=algo)
        assert default == from_mapping(rows[f"{algo}-tuned"].config)  # the study trains exactly this file
        assert default.env.observation.position and default.agent.batch_size == 128
        assert train.parse_args(["--algo", algo, "--paper"]).paper


def test_overrides_reach_every_section():
    cfg = load_run_config(algo="sac", overrides=["agent.batch_size=128", "env.wind.enabled=false", "train.seed=4"])
    assert cfg.agent.batch_size == 128 and cfg.env.wind.enabled is False and cfg.train.seed == 4
    with pytest.raises(ConfigError, match="agent.batch_sise"):
        load_run_config(algo="sac", overrides=["agent.batch_sise=3"])
    with pytest.raises(ConfigError, match="train.total_steps"):
        load_run_config(algo="sac", overrides=["train.total_steps=many"])
    with pytest.raises(ConfigError, match="policy_noise"):
        load_run_config(algo="sac", overrides=["agent.policy_noise=0.1"])  # a TD3 key is unknown to SAC


def test_cli_rejects_bad_input_without_training(tmp_path, capsys):
    assert train.main(["--algo", "sac", "--set", "agent.nope=1", "--run-dir", str(tmp_path / "r")]) == 2
    assert "agent.nope" in capsys.readouterr().err
    bad = tmp_path / "bad.yaml"
    bad.write_text("algo: sac\nagent: [1, 2\n")
    assert train.main(["--config", str(bad), "--run-dir", str(tmp_path / "r")]) == 2
    assert "malformed YAML" in capsys.readouterr().err
    assert not (tmp_path / "r" / "checkpoint.pt").exists()


def test_cli_trains_and_refuses_to_overwrite(tmp_path, capsys):
    args = ["--algo", "td3", "--paper", "--steps", "300", "--set", "agent.hidden=[16]", "--set", "train.warmup_steps=100",
            "--set", "train.eval_every=0", "--run-dir", str(tmp_path), "--no-progress"]
    assert train.main(args) == 0
    out = capsys.readouterr().out
    assert "tensorboard --logdir" in out and str(tmp_path) in out
    assert train.main(args) == 2
    assert "--resume" in capsys.readouterr().err


def test_gymnasium_env_trains(tmp_path):
    pytest.importorskip("gymnasium")
    cfg = from_mapping(
        {"algo": "sac", "agent": {"hidden": [16], "batch_size": 16}, "gym_env": "Pendulum-v1",
         "train": {"total_steps": 300, "warmup_steps": 100, "eval_every": 300, "eval_episodes": 1, "checkpoint_every": 0}}
    )
    summary = Trainer(cfg, tmp_path / "run", progress=False, device="auto").run()
    assert summary["finished"] and summary["episodes"] == 1  # Pendulum episodes are 200 steps
    policy = load_policy(tmp_path / "run")
    assert policy.gym_env == "Pendulum-v1"


def test_evaluate_flies_a_gymnasium_policy_on_its_env_with_its_action_scaling(tmp_path, capsys):
    gym = pytest.importorskip("gymnasium")
    from softland import evaluate

    cfg = from_mapping(
        {"algo": "sac", "agent": {"hidden": [16], "batch_size": 16}, "gym_env": "Pendulum-v1",
         "train": {"total_steps": 300, "warmup_steps": 100, "eval_every": 0, "checkpoint_every": 0}}
    )
    Trainer(cfg, tmp_path / "run", progress=False).run()
    assert evaluate.main(["--policy", str(tmp_path / "run"), "--episodes", "3", "--seed", "7", "--json", str(tmp_path / "e.json")]) == 0
    assert "episode return: mean" in capsys.readouterr().out
    reported = json.loads((tmp_path / "e.json").read_text())["episode_return"]["mean"]
    policy, env, returns = load_policy(tmp_path / "run"), gym.make("Pendulum-v1"), []
    low, high = env.action_space.low, env.action_space.high
    for k in range(3):  # by hand: Pendulum's torque is [-2, 2], the policy's action [-1, 1]
        obs, _ = env.reset(seed=7 + k)
        total, done = 0.0, False
        while not done:
            a = policy(obs[None].astype(np.float32))[0]
            obs, r, terminated, truncated, _ = env.step(low + (a + 1) / 2 * (high - low))
            total, done = total + r, terminated or truncated
        returns.append(total)
    assert reported == pytest.approx(np.mean(returns), rel=1e-5)
    for args in (["--scenario", "x.yaml"], ["--fuel-bound"]):
        assert evaluate.main(["--policy", str(tmp_path / "run"), *args]) == 2
        assert "Gymnasium env Pendulum-v1" in capsys.readouterr().err


def test_a_device_torch_cannot_see_is_refused_in_one_line(tmp_path, capsys):
    import torch

    from softland import evaluate

    if torch.cuda.is_available():
        pytest.skip("this machine has a GPU: --device cuda is valid here")
    assert train.main(["--algo", "sac", "--device", "cuda", "--run-dir", str(tmp_path / "r")]) == 2
    assert "--device cuda" in capsys.readouterr().err and not (tmp_path / "r").exists()
    policy = ROOT / "results" / "policies" / "sac-tuned_seed0.pt"
    assert evaluate.main(["--policy", str(policy), "--device", "cuda", "--episodes", "2"]) == 2
    assert "--device cuda" in capsys.readouterr().err
    assert evaluate.main(["--policy", str(policy), "--device", "auto", "--episodes", "2"]) == 0


def test_sigint_saves_a_checkpoint_that_resumes(tmp_path):
    import os
    import signal
    import subprocess
    import sys
    import time

    run = tmp_path / "run"
    cmd = [sys.executable, "-m", "softland.train", "--algo", "sac", "--paper", "--steps", "100000", "--run-dir", str(run), "--no-progress",
           "--set", "agent.hidden=[16]", "--set", "agent.batch_size=16", "--set", "train.warmup_steps=200",
           "--set", "train.log_every=100", "--set", "train.eval_every=0", "--set", "train.checkpoint_every=0"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 120
    while not (run / "progress.json").exists() and time.time() < deadline:
        time.sleep(0.2)
    assert (run / "progress.json").exists(), proc.communicate()
    os.kill(proc.pid, signal.SIGINT)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "--resume" in out
    trainer = Trainer(from_mapping(json.loads(json.dumps(_yaml(run / "config.yaml")))), run, resume=True, progress=False)
    assert 0 < trainer.step < 100000
    assert json.loads((run / "progress.json").read_text())["step"] == trainer.step  # current, not the last log step's


def _yaml(path):
    import yaml

    return yaml.safe_load(path.read_text())


def test_an_injected_env_is_evaluated_on_copies_of_itself(tmp_path):
    from double_integrator import DoubleIntegrator

    def cfg(eval_every):
        return from_mapping({"algo": "sac", "agent": {"hidden": [16], "batch_size": 16},
                             "train": {"total_steps": 400, "warmup_steps": 100, "eval_every": eval_every, "eval_episodes": 5,
                                       "checkpoint_every": 0}})

    trainer = Trainer(cfg(200), tmp_path / "eval", progress=False, env=DoubleIntegrator())
    trainer.run()
    rows = [r.split(",") for r in (tmp_path / "eval" / "evals.csv").read_text().splitlines()[1:]]
    assert [r[0] for r in rows] == ["200", "400"] and rows[-1][1] == ""  # no success rate: the task has none
    # the last evaluation: five consecutive 40-step episodes of a DoubleIntegrator reset with eval_seed
    env = DoubleIntegrator(1)
    obs, _ = env.reset(seed=trainer.cfg.train.eval_seed)
    returns, total = [], 0.0
    while len(returns) < 5:
        obs, r, _, truncated, _ = env.step(trainer.act_deterministic(obs))
        total += float(r[0])
        if truncated[0]:
            returns, total = returns + [total], 0.0
    assert float(rows[-1][2]) == pytest.approx(np.mean(returns), rel=1e-9)
    # evaluating never disturbs training: the curve is the one of a run without evaluations
    Trainer(cfg(0), tmp_path / "plain", progress=False, env=DoubleIntegrator()).run()
    assert (tmp_path / "eval" / "episodes.csv").read_text() == (tmp_path / "plain" / "episodes.csv").read_text()
    assert load_policy(tmp_path / "eval").scenario is None


def test_tensorboard_has_stable_baselines3_tags_the_lander_extras_and_the_config(tmp_path):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    cfg = from_mapping({"algo": "sac", "agent": {"hidden": [16], "batch_size": 16, "autotune": True, "actor_lr": 2e-4},
                        "train": {"total_steps": 800, "warmup_steps": 200, "eval_every": 400, "eval_episodes": 2,
                                  "checkpoint_every": 0, "log_every": 100}})
    Trainer(cfg, tmp_path, progress=False).run()
    events = EventAccumulator(str(tmp_path / "tb"), size_guidance={"tensors": 0}).Reload()
    scalars = set(events.Tags()["scalars"])
    sb3 = {"rollout/ep_rew_mean", "rollout/ep_len_mean", "rollout/success_rate", "train/actor_loss", "train/critic_loss",
           "train/ent_coef", "train/ent_coef_loss", "train/learning_rate", "time/fps", "eval/mean_reward", "eval/success_rate",
           "eval/mean_ep_length"}
    assert sb3 <= scalars, sb3 - scalars
    assert events.Scalars("rollout/ep_rew_mean")[0].step <= 200  # logged from the warm-up on, as SB3 does
    assert all(e.value == pytest.approx(2e-4) for e in events.Scalars("train/learning_rate"))
    assert all(e.value > 1 for e in events.Scalars("eval/mean_ep_length"))
    assert {"rollout/reward_velocity", "rollout/reward_goal"} <= scalars  # the lander's reward terms beside them
    text = events.Tensors("config/text_summary")[0].tensor_proto.string_val[0].decode()
    assert "algo: sac" in text and "total_steps: 800" in text
    assert [e.step for e in events.Scalars("eval/success_rate")] == [400, 800]
    short = from_mapping({**to_dict(cfg), "train": {**to_dict(cfg)["train"], "total_steps": 350, "log_every": 1000, "eval_every": 0}})
    Trainer(short, tmp_path / "short", progress=False).run()  # shorter than log_every: logged once, at its end
    events = EventAccumulator(str(tmp_path / "short" / "tb")).Reload()
    assert [e.step for e in events.Scalars("time/fps")] == [350] and [e.step for e in events.Scalars("train/actor_loss")] == [350]
