"""Agent benchmarks behind ``python -m softland.bench update|train`` (one torch thread unless told)."""

from __future__ import annotations

import statistics
import tempfile
import time
from pathlib import Path

import numpy as np
import torch
from torch.utils.flop_counter import FlopCounterMode

from softland.agents import ALGORITHMS, make_agent
from softland.buffers import ReplayBuffer
from softland.hooks import Hook


def matmul_rate(batch: int = 256, width: int = 200, repeats: int = 5, count: int = 200) -> float:
    """FLOP/s of a (batch x width) @ (width x width) matmul on torch's threads, median of repeats."""
    a, w = torch.randn(batch, width), torch.randn(width, width)
    for _ in range(20):
        a @ w
    rates = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(count):
            a @ w
        rates.append(2.0 * batch * width * width * count / (time.perf_counter() - t0))
    return statistics.median(rates)


def _filled_buffer(obs_dim: int, act_dim: int, n: int = 20_000) -> ReplayBuffer:
    rng = np.random.default_rng(0)
    buf = ReplayBuffer(obs_dim, act_dim, n, seed=0)
    buf.add(
        rng.normal(size=(n, obs_dim)), rng.uniform(-1, 1, (n, act_dim)), rng.normal(size=n),
        rng.normal(size=(n, obs_dim)), rng.random(n) < 0.01,
    )
    return buf


def bench_update(algos, obs_dim: int = 16, act_dim: int = 6, count: int = 40, repeats: int = 5, batch: int = 256) -> list[dict]:
    """Updates/s of each algorithm's Tables 2-4 networks at ``batch``, on torch's threads as set."""
    import dataclasses

    rate = matmul_rate(batch)
    threads = torch.get_num_threads()
    print(f"matmul {batch}x200 @ 200x200 on {threads} thread(s): {rate / 1e9:.1f} GFLOP/s")
    rows = []
    count = max(8, count * 256 // batch)
    for algo in algos:
        cfg = dataclasses.replace(ALGORITHMS[algo].config(), batch_size=batch)  # Tables 2-4 networks: 3 x 200
        agent = make_agent(algo, obs_dim, act_dim, cfg, seed=0)
        buf = _filled_buffer(obs_dim, act_dim)
        for _ in range(5):
            agent.update(buf.sample(cfg.batch_size))
        # FLOPs averaged over a whole delay cycle (TD3 updates its actor every other call)
        cycle = getattr(cfg, "policy_delay", 1)
        with FlopCounterMode(display=False) as fc:
            for _ in range(cycle):
                agent.update(buf.sample(cfg.batch_size))
        flops = fc.get_total_flops() / cycle
        batches = [buf.sample(cfg.batch_size) for _ in range(count)]
        speeds = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            for b in batches:
                agent.update(b)
            speeds.append(count / (time.perf_counter() - t0))
        ups = statistics.median(speeds)
        frac = flops * ups / rate
        rows.append({"algo": algo, "batch": batch, "threads": threads, "updates_per_s": ups, "us_per_sample": 1e6 / (ups * batch),
                     "flops_per_update": flops, "matmul_flops_per_s": rate, "matmul_fraction": frac})
        print(f"{algo}: {ups:7.1f} updates/s of batch {batch} ({1e6 / (ups * batch):.1f} us a sample), {flops / 1e6:6.0f} MFLOP/update, "
              f"{frac:.0%} of the matmul rate")
    return rows


def _time_softland(env_id: str, steps: int, warmup: int, shared_trunk: bool) -> float:
    from softland.agents import SAC
    from softland.agents.base import adam
    from softland.agents.networks import GaussianActor
    from softland.runconfig import from_mapping
    from softland.trainer import Trainer

    cfg = from_mapping(
        {
            "algo": "sac",
            "agent": {"hidden": [200, 200, 200], "batch_size": 256, "actor_lr": 1e-3, "critic_lr": 1e-3},
            "train": {"total_steps": steps, "warmup_steps": warmup, "eval_every": 0, "checkpoint_every": 0, "buffer_size": steps},
            "gym_env": env_id,
            "env": None,
        }
    )
    agent = None
    if shared_trunk:  # SB3's actor: one trunk, two heads (Fig. 4c has two separate paths)
        import gymnasium as gym

        probe = gym.make(env_id)
        obs_dim, act_dim = int(np.prod(probe.observation_space.shape)), int(np.prod(probe.action_space.shape))
        agent = SAC(obs_dim, act_dim, cfg.agent, seed=0)
        agent.actor = GaussianActor(obs_dim, act_dim, cfg.agent.hidden, cfg.agent.log_std_min, cfg.agent.log_std_max, shared_trunk=True)
        agent.actor_opt = adam(agent.actor.parameters(), cfg.agent.actor_lr)
    with tempfile.TemporaryDirectory() as d:
        trainer = Trainer(cfg, d, progress=False, agent=agent)
        t0 = time.perf_counter()
        trainer.run()
        return steps / (time.perf_counter() - t0)


def _time_sb3(env_id: str, steps: int, warmup: int) -> float:
    import gymnasium as gym
    from stable_baselines3 import SAC as SB3SAC

    env = gym.make(env_id)
    model = SB3SAC(
        "MlpPolicy", env, learning_rate=1e-3, buffer_size=steps, learning_starts=warmup, batch_size=256,
        tau=0.005, gamma=0.99, train_freq=1, gradient_steps=1, ent_coef=0.05,
        policy_kwargs={"net_arch": [200, 200, 200]}, device="cpu", seed=0, verbose=0,
    )
    t0 = time.perf_counter()
    model.learn(total_timesteps=steps)
    return steps / (time.perf_counter() - t0)


def bench_train(env_id: str, steps: int = 3000, warmup: int = 500) -> dict:
    """End-to-end SAC env-steps/s through the Gymnasium env: softland vs Stable-Baselines3, same run."""
    import softland  # noqa: F401  (registers the lander id)

    torch.set_num_threads(1)
    out = {"env": env_id, "steps": steps, "warmup": warmup}
    out["softland_shared_trunk"] = _time_softland(env_id, steps, warmup, shared_trunk=True)
    print(f"softland SAC (shared trunk, as SB3): {out['softland_shared_trunk']:.1f} env-steps/s", flush=True)
    out["softland_two_paths"] = _time_softland(env_id, steps, warmup, shared_trunk=False)
    print(f"softland SAC (two paths, Fig. 4c):   {out['softland_two_paths']:.1f} env-steps/s", flush=True)
    try:
        out["sb3"] = _time_sb3(env_id, steps, warmup)
    except ImportError:
        print("stable-baselines3 is not installed (pip install -e .[bench]); no comparison")
        return out
    print(f"Stable-Baselines3 SAC:               {out['sb3']:.1f} env-steps/s")
    out["speedup_same_networks"] = out["softland_shared_trunk"] / out["sb3"]
    print(f"speed-up with the same networks: {out['speedup_same_networks']:.2f}x")
    return out


VALIDATION_SEED = 31337  # the validation landers (softland.sweep's default): never Table 5's


class _TimeToTarget(Hook):
    """After each in-training evaluation: the success on ``episodes`` validation landers, and the
    training wall-clock (the validations' own time left out) when it first reaches ``target``."""

    def __init__(self, episodes: int, target: float):
        self.episodes, self.target, self.spent, self.curve, self.reached = episodes, target, 0.0, [], None

    def on_evaluate(self, trainer, evaluation) -> None:
        t0 = time.perf_counter()
        success = trainer.task.evaluate(trainer.act_deterministic, self.episodes, VALIDATION_SEED).success_rate or 0.0
        self.spent += time.perf_counter() - t0
        wall = time.perf_counter() - self.start - self.spent
        self.curve.append({"env_steps": trainer.step, "wall_s": wall, "validation_success": success})
        print(f"step {trainer.step}: {100 * success:.1f}% of {self.episodes} validation landers, {wall:.0f} s", flush=True)
        if self.reached is None and success >= self.target:
            self.reached = {"env_steps": trainer.step, "wall_s": wall}

    def on_start(self, trainer) -> None:
        self.start = time.perf_counter()


def bench_config(config: Path, run_dir: Path, episodes: int = 100, target: float = 0.95) -> dict:
    """One training run of a run config on this machine: env steps/s, gradient updates/s, and the
    wall-clock until its policy first lands ``target`` of ``episodes`` validation landers (checked
    at each of the config's in-training evaluations; the checks' own time is not counted)."""
    from softland.runconfig import load_run_config
    from softland.trainer import Trainer

    cfg = load_run_config(config, [])
    if not cfg.train.eval_every:
        raise ValueError(f"{config}: train.eval_every is 0, so there is no moment to check the validation landers at")
    clock = _TimeToTarget(episodes, target)
    trainer = Trainer(cfg, run_dir, progress=False, hooks=[clock])
    t0 = time.perf_counter()
    summary = trainer.run()
    wall = time.perf_counter() - t0 - clock.spent
    out = {"config": str(config), "num_envs": cfg.train.num_envs, "env_steps": summary["step"], "wall_s": wall,
           "env_steps_per_s": summary["step"] / wall, "updates": trainer.agent.updates, "updates_per_s": trainer.agent.updates / wall,
           "batch_size": cfg.agent.batch_size, "target": target, "validation_episodes": episodes,
           "time_to_target": clock.reached, "curve": clock.curve}
    reached = "never" if clock.reached is None else f"after {clock.reached['wall_s']:.0f} s ({clock.reached['env_steps']} env steps)"
    print(f"{config}: {out['env_steps_per_s']:.0f} env steps/s, {out['updates_per_s']:.1f} updates/s of batch {cfg.agent.batch_size}; "
          f"{100 * target:.0f}% of validation landers {reached}")
    return out
