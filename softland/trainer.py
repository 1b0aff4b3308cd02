"""The one training loop for every agent: collect, store, update, log, evaluate, checkpoint.

A run directory holds ``config.yaml`` (resolved), ``tb/`` (tensorboard events),
``episodes.csv`` and ``evals.csv`` (the curves behind Fig. 5), ``checkpoint.pt``
(everything for an exact resume) and ``policy.pt`` (the final policy; with
``train.keep_best`` the policy of the best in-training evaluation, the last one
then in ``policy_last.pt``; with ``train.select_episodes`` also ``candidates/`` (every
evaluation's policy) and ``selection.csv`` (how each flew the selection landers)).
"""

from __future__ import annotations

import copy
import csv
import dataclasses
import os
import shutil
import signal
import threading
import time
from collections import deque
from pathlib import Path

import numpy as np
import torch
import yaml

from softland.agents import make_agent
from softland.agents.networks import polyak_update
from softland.buffers import ReplayBuffer
from softland.checkpoint import CheckpointError, WriteError, load_file, save_file, write_json
from softland.config import ConfigError, to_dict
from softland.env.reward import REWARD_TERMS
from softland.env.vector import Outcome, VectorLanderEnv
from softland.runconfig import RunConfig, from_mapping
from softland.rundir import DirectoryLock

CHECKPOINT_FORMAT = "softland-checkpoint"
RUN_FILES = ("checkpoint.pt", "policy.pt", "episodes.csv")  # a fresh run refuses a directory holding any of them
RESUMABLE_KEYS = ("total_steps",)  # train.* keys a resume may change: extending a run
EPISODE_FIELDS = ["step", "episode", "return", "length", "outcome"] + [f"reward_{k}" for k in REWARD_TERMS]


class GymnasiumVectorEnv:
    """Any Gymnasium env with Box spaces behind the trainer's interface (actions in [-1, 1])."""

    def __init__(self, env_id: str, num_envs: int):
        import gymnasium as gym
        from gymnasium.vector import AutoresetMode

        self.env = gym.make_vec(
            env_id, num_envs=num_envs, vectorization_mode="sync", vector_kwargs={"autoreset_mode": AutoresetMode.SAME_STEP}
        )
        obs_space, act_space = self.env.single_observation_space, self.env.single_action_space
        if not isinstance(obs_space, gym.spaces.Box) or not isinstance(act_space, gym.spaces.Box):
            raise ValueError(f"{env_id}: softland's agents need Box observation and action spaces")
        self.num_envs = num_envs
        self.obs_dim = int(np.prod(obs_space.shape))
        self.act_dim = int(np.prod(act_space.shape))
        self.low, self.high = act_space.low.astype(np.float64), act_space.high.astype(np.float64)

    def reset(self, seed: int | None = None):
        obs, _ = self.env.reset(seed=seed)
        return obs.reshape(self.num_envs, -1).astype(np.float32), {}

    def step(self, action: np.ndarray):
        scaled = self.low + 0.5 * (np.clip(action, -1, 1) + 1.0) * (self.high - self.low)
        obs, reward, terminated, truncated, infos = self.env.step(scaled.reshape((self.num_envs, *self.env.single_action_space.shape)))
        obs = obs.reshape(self.num_envs, -1).astype(np.float32)
        info = {}
        done = terminated | truncated
        if done.any():
            final = obs.copy()
            for i in np.flatnonzero(done):
                final[i] = np.asarray(infos["final_obs"][i], dtype=np.float32).reshape(-1)
            info["final_obs"] = final
        return obs, np.asarray(reward, dtype=np.float64), terminated, truncated, info


def make_train_env(cfg: RunConfig):
    if cfg.gym_env is not None:
        return GymnasiumVectorEnv(cfg.gym_env, cfg.train.num_envs)
    return VectorLanderEnv(cfg.train.num_envs, cfg.env)


def evaluate_policy(cfg: RunConfig, policy, episodes: int, seed: int) -> dict:
    """Deterministic evaluation on fixed seeds: the lander's Monte Carlo report, or mean return for a Gymnasium env."""
    if cfg.gym_env is None:
        from softland.evaluate import report, run_episodes

        return report(run_episodes(cfg.env, lambda env: policy, episodes, seed))
    env = GymnasiumVectorEnv(cfg.gym_env, 1)
    returns = []
    for i in range(episodes):
        obs, _ = env.reset(seed=seed + i)
        total, done = 0.0, False
        while not done:
            obs, r, te, tr, _ = env.step(policy(obs))
            total += float(r[0])
            done = bool(te[0] or tr[0])
        returns.append(total)
    return {"episodes": episodes, "episode_return": {"mean": float(np.mean(returns)), "median": float(np.median(returns))}}


class Trainer:
    """Train ``cfg`` into ``run_dir``; ``resume=True`` continues from its checkpoint exactly."""

    def __init__(self, cfg: RunConfig, run_dir: str | Path, resume: bool = False, progress: bool = True, env=None):
        """``env`` replaces the configured environment with any object of the same batched
        interface (num_envs, obs_dim, act_dim, reset, step; state_dict for exact resumes)."""
        self.cfg, self.run_dir, self.progress = cfg, Path(run_dir), progress
        tc = cfg.train
        self.lock = DirectoryLock(self.run_dir).acquire()  # refuses a directory another live process trains in
        if not resume:
            held = [name for name in RUN_FILES if (self.run_dir / name).exists()]
            if held:
                self.lock.release()
                raise CheckpointError(f"{self.run_dir} already holds {', '.join(held)}: continue it with "
                                      f"python -m softland.train --resume {self.run_dir}, or train into another directory")
        torch.set_num_threads(tc.torch_threads)
        self.env = env if env is not None else make_train_env(cfg)
        _check_buffer_memory(tc, self.env.obs_dim, self.env.act_dim)
        self.agent = make_agent(cfg.algo, self.env.obs_dim, self.env.act_dim, cfg.agent, seed=tc.seed)
        # The policy that is evaluated and delivered: the actor, or a Polyak average of its
        # weights along training, which smooths the swings of the last updates (SWA-style).
        self.policy_avg = copy.deepcopy(self.agent.actor).requires_grad_(False) if tc.policy_average else None
        self.buffer = ReplayBuffer(self.env.obs_dim, self.env.act_dim, tc.buffer_size, seed=tc.seed + 2,
                                   n_step=tc.n_step, gamma=cfg.agent.gamma, num_envs=tc.num_envs)
        self.rng = np.random.default_rng(tc.seed + 3)  # warm-up actions
        self.step = 0
        self.episodes = 0
        self.update_credit = 0.0
        self.recent: deque = deque(maxlen=100)  # (return, landed) of the latest episodes
        n = tc.num_envs
        self.ep_return, self.ep_length = np.zeros(n), np.zeros(n, dtype=np.int64)
        self.ep_terms = {k: np.zeros(n) for k in REWARD_TERMS}
        self.pending_rows: list[list] = []
        self.wall_s = 0.0  # training wall-clock, summed over resumed attempts
        self.best: tuple | None = None  # (score, step) of the best evaluation so far
        self.metrics: dict[str, torch.Tensor] = {}
        self.stop_requested = False
        if resume:
            self._load_checkpoint()
        else:
            self.obs, _ = self.env.reset(seed=tc.seed)
            self._write_config()
            for name, header in (("episodes.csv", EPISODE_FIELDS), ("evals.csv", ["step", "success_rate", "return_mean", "landing_error_median"])):
                _write_rows(self.run_dir / name, [header], "w")

    # ---------------------------------------------------------------- checkpoints
    @property
    def checkpoint_path(self) -> Path:
        return self.run_dir / "checkpoint.pt"

    def _write_config(self) -> None:
        path = self.run_dir / "config.yaml"
        try:
            path.write_text(yaml.safe_dump(to_dict(self.cfg), sort_keys=False))
        except OSError as e:
            raise WriteError(f"cannot write {path}: {e.strerror}") from None

    def save_checkpoint(self) -> None:
        _write_rows(self.run_dir / "episodes.csv", self.pending_rows)
        self.pending_rows = []
        env_state = self.env.state_dict() if hasattr(self.env, "state_dict") else None
        save_file(
            self.checkpoint_path,
            CHECKPOINT_FORMAT,
            {
                "config": to_dict(self.cfg),
                "agent": self.agent.state_dict(),
                "policy_avg": self.policy_avg.state_dict() if self.policy_avg is not None else None,
                "buffer": self.buffer.state_dict(),
                "env": env_state,
                "trainer": {
                    "step": self.step,
                    "episodes": self.episodes,
                    "update_credit": self.update_credit,
                    "wall_s": self.wall_s,
                    "best": self.best,
                    "rng": self.rng.bit_generator.state,
                    "obs": self.obs,
                    "recent": list(self.recent),
                    "ep_return": self.ep_return,
                    "ep_length": self.ep_length,
                    "ep_terms": self.ep_terms,
                },
            },
        )

    def _load_checkpoint(self) -> None:
        ck = load_file(self.checkpoint_path, CHECKPOINT_FORMAT)
        changes = resume_changes(from_mapping(ck["config"]), self.cfg, self.run_dir)
        self.agent.load_state_dict(ck["agent"])
        if self.policy_avg is not None:
            self.policy_avg.load_state_dict(ck["policy_avg"] or self.agent.actor.state_dict())
        self.buffer.load_state_dict(ck["buffer"])
        t = ck["trainer"]
        self.step, self.episodes, self.update_credit = t["step"], t["episodes"], t["update_credit"]
        self.wall_s = t["wall_s"]
        self.best = t.get("best")
        self.rng.bit_generator.state = t["rng"]
        self.recent.extend(t["recent"])
        self.ep_return, self.ep_length, self.ep_terms = t["ep_return"], t["ep_length"], t["ep_terms"]
        if ck["env"] is not None:
            self.env.load_state_dict(ck["env"])
            self.obs = t["obs"]
        else:  # a Gymnasium env cannot be restored: episodes in flight restart
            self.obs, _ = self.env.reset(seed=self.cfg.train.seed + self.step)
            self.ep_return[:] = 0
            self.ep_length[:] = 0
        _truncate_csv(self.run_dir / "episodes.csv", self.step)
        _truncate_csv(self.run_dir / "evals.csv", self.step)
        if changes:
            self._write_config()
        note = "; ".join(f"train.{k}: {a!r} -> {b!r}" for k, (a, b) in changes.items()) or "no change"
        _write_rows(self.run_dir / "resume.log", [[f"step {self.step}: resumed ({note})"]])

    # ---------------------------------------------------------------- the loop
    def run(self) -> dict:
        tc = self.cfg.train
        from torch.utils.tensorboard import SummaryWriter
        from tqdm import tqdm

        self.lock.acquire()
        writer = SummaryWriter(str(self.run_dir / "tb"), purge_step=self.step if self.step else None)
        bar = tqdm(total=tc.total_steps, initial=self.step, unit="step", disable=not self.progress, dynamic_ncols=True)
        old_handler = None
        if threading.current_thread() is threading.main_thread():
            old_handler = signal.signal(signal.SIGINT, self._request_stop)
        t_last, step_last = time.perf_counter(), self.step
        t_start, wall_start = t_last, self.wall_s
        try:
            while self.step < tc.total_steps and not self.stop_requested:
                prev = self.step
                self._collect(writer)
                self._learn()
                if _crossed(prev, self.step, tc.log_every):
                    now = time.perf_counter()
                    sps = (self.step - step_last) / max(now - t_last, 1e-9)
                    t_last, step_last = now, self.step
                    self._log(writer, sps)
                    bar.set_postfix(self._postfix(), refresh=False)
                    self._write_progress(sps)
                if tc.eval_every and _crossed(prev, self.step, tc.eval_every):
                    self._evaluate(writer)
                if tc.checkpoint_every and _crossed(prev, self.step, tc.checkpoint_every):
                    self.wall_s = wall_start + time.perf_counter() - t_start
                    self.save_checkpoint()
                bar.update(self.step - prev)
            self.wall_s = wall_start + time.perf_counter() - t_start
            self.save_checkpoint()
            summary = {"step": self.step, "episodes": self.episodes, "finished": False, "wall_s": self.wall_s,
                       **self._postfix_values()}
            chosen = self._deliver() if self.step >= tc.total_steps and not self.stop_requested else None
            if chosen is None:  # interrupted: the current policy, so that the run can be evaluated as it stands
                self._save_policy("policy.pt")
                return summary
            summary["finished"] = True
            if tc.keep_best:
                summary["policy_step"] = chosen
            write_json(self.run_dir / "summary.json", summary)
            return summary
        finally:
            bar.close()
            writer.close()
            if old_handler is not None:
                signal.signal(signal.SIGINT, old_handler)
            self.lock.release()

    def _deliver(self) -> int | None:
        """Write the final ``policy.pt``; return the step of the chosen policy, or None when a
        stop was requested during the choice (a resume makes it again)."""
        tc = self.cfg.train
        if not tc.keep_best:
            self._save_policy("policy.pt")
            return tc.total_steps
        self._save_policy("policy_last.pt")
        choice = self._select() if tc.select_episodes else (self.best[1], self.run_dir / "policy_best.pt")
        if choice is None:
            return None
        step, chosen = choice
        tmp = self.run_dir / "policy.pt.tmp"
        shutil.copyfile(chosen, tmp)
        tmp.replace(self.run_dir / "policy.pt")
        return step

    @property
    def policy(self) -> torch.nn.Module:
        """The deterministic policy that evaluations fly and ``policy.pt`` holds."""
        return self.policy_avg if self.policy_avg is not None else self.agent.actor

    def _save_policy(self, name: str) -> None:
        from softland.policy import save_policy

        lander = self.cfg.gym_env is None
        save_policy(self.policy, self.cfg.algo, self.cfg.agent, self.env.obs_dim, self.env.act_dim,
                    self.cfg.env if lander else None, self.cfg.gym_env, self.run_dir / name)

    def _write_progress(self, steps_per_s: float) -> None:
        """``progress.json``: where this run is, for whoever watches it from outside."""
        info = {"step": self.step, "total_steps": self.cfg.train.total_steps, "episodes": self.episodes,
                "steps_per_s": steps_per_s, **self._postfix_values()}
        write_json(self.run_dir / "progress.json", info)

    def _request_stop(self, signum, frame) -> None:
        self.stop_requested = True

    def _collect(self, writer) -> None:
        tc = self.cfg.train
        if self.step < tc.warmup_steps:
            action = self.rng.uniform(-1.0, 1.0, size=(tc.num_envs, self.env.act_dim)).astype(np.float32)
        else:
            action = self.agent.act(self.obs)
        next_obs, reward, terminated, truncated, info = self.env.step(action)
        done = terminated | truncated
        real_next = next_obs
        if done.any():
            real_next = next_obs.copy()
            real_next[done] = info["final_obs"][done]
        self.buffer.add(self.obs, action, reward, real_next, terminated, truncated)
        self.ep_return += reward
        self.ep_length += 1
        terms = info.get("reward_terms")
        if terms is not None:
            for k in REWARD_TERMS:
                self.ep_terms[k] += terms[k]
        self.obs = next_obs
        self.step += tc.num_envs
        for i in np.flatnonzero(done):
            outcome = int(info["outcome"][i]) if "outcome" in info else -1
            landed = outcome == Outcome.LANDED
            self.episodes += 1
            self.recent.append((float(self.ep_return[i]), landed, outcome))
            self.pending_rows.append(
                [self.step, self.episodes, float(self.ep_return[i]), int(self.ep_length[i]), outcome]
                + [float(self.ep_terms[k][i]) for k in REWARD_TERMS]
            )
            writer.add_scalar("train/episode_return", self.ep_return[i], self.step)
            writer.add_scalar("train/episode_length", self.ep_length[i], self.step)
            if terms is not None:
                for k in REWARD_TERMS:
                    writer.add_scalar(f"reward/{k}", self.ep_terms[k][i], self.step)
            self.ep_return[i], self.ep_length[i] = 0.0, 0
            for k in REWARD_TERMS:
                self.ep_terms[k][i] = 0.0

    def _learn(self) -> None:
        tc = self.cfg.train
        if self.step < tc.warmup_steps:
            return
        self.update_credit += tc.num_envs * tc.updates_per_step
        batch_size = self.cfg.agent.batch_size
        if tc.lr_schedule == "linear":
            self._anneal_learning_rates(1.0 - self.step / tc.total_steps)
        while self.update_credit >= 1.0:
            self.metrics = self.agent.update(self.buffer.sample(batch_size))
            if self.policy_avg is not None:
                polyak_update(self.policy_avg, self.agent.actor, tc.policy_average)
            self.update_credit -= 1.0

    def _anneal_learning_rates(self, fraction: float) -> None:
        """Every optimiser's rate at ``fraction`` of its configured value; "initial_lr" (the name
        torch's schedulers use) keeps that value in the optimiser's state, so a resume goes on."""
        for opt in self.agent.optimizers().values():
            for group in opt.param_groups:
                group["lr"] = group.setdefault("initial_lr", group["lr"]) * fraction

    def _postfix_values(self) -> dict:
        if not self.recent:
            return {"recent_return": None, "recent_success": None}
        rets = [r for r, _, _ in self.recent]
        lander = self.cfg.gym_env is None
        return {
            "recent_return": float(np.mean(rets)),
            "recent_success": float(np.mean([s for _, s, _ in self.recent])) if lander else None,
        }

    def _postfix(self) -> dict:
        v = self._postfix_values()
        out = {"ep": self.episodes}
        if v["recent_return"] is not None:
            out["ret"] = f"{v['recent_return']:.1f}"
        if v["recent_success"] is not None:
            out["success"] = f"{v['recent_success']:.0%}"
        return out

    def _log(self, writer, steps_per_s: float) -> None:
        writer.add_scalar("perf/steps_per_s", steps_per_s, self.step)
        v = self._postfix_values()
        if v["recent_success"] is not None:
            writer.add_scalar("train/success_rate", v["recent_success"], self.step)
        for k, t in self.metrics.items():
            group = "loss" if k.startswith("loss") else ("q" if k.startswith("q") else "agent")
            writer.add_scalar(f"{group}/{k}", float(t), self.step)

    def _evaluate(self, writer) -> dict:
        tc = self.cfg.train
        rep = evaluate_policy(self.cfg, self._deterministic_action, tc.eval_episodes, tc.eval_seed)
        ret = rep["episode_return"]["mean"]
        writer.add_scalar("eval/return", ret, self.step)
        success = rep.get("success_rate")
        err = rep.get("landing_error_m", {}).get("median")
        if success is not None:
            writer.add_scalar("eval/success_rate", success, self.step)
        if err is not None:
            writer.add_scalar("eval/landing_error_median", err, self.step)
        _write_rows(self.run_dir / "evals.csv", [[self.step, success, ret, err]])
        score = (success if success is not None else 0.0, ret)
        if tc.keep_best and (self.best is None or score > tuple(self.best[0])):
            self.best = (score, self.step)
            self._save_policy("policy_best.pt")
        if tc.select_episodes:
            (self.run_dir / "candidates").mkdir(exist_ok=True)
            self._save_policy(f"candidates/step{self.step:08d}.pt")
        return rep

    def _select(self) -> tuple[int, Path] | None:
        """Fly every evaluation's policy on ``select_episodes`` landers of their own
        (SeedSequence(eval_seed + 1)); return the step and file of the best (success, then return).

        The in-training evaluations fly the same ``eval_episodes`` landers every time, so the
        best of many of them is partly the policy that suits those landers; one larger set of
        landers that no evaluation has seen ranks the candidates without that bias.
        """
        from softland.policy import load_policy

        tc = self.cfg.train
        rows, best = [], None
        for path in sorted((self.run_dir / "candidates").glob("step*.pt")):
            if self.stop_requested:
                return None
            step = int(path.stem[4:])
            rep = evaluate_policy(self.cfg, load_policy(path), tc.select_episodes, tc.eval_seed + 1)
            success, ret = rep.get("success_rate"), rep["episode_return"]["mean"]
            rows.append([step, success, ret, rep.get("landing_error_m", {}).get("median")])
            score = (success if success is not None else 0.0, ret)
            if best is None or score > best[0]:
                best = (score, step, path)
        _write_rows(self.run_dir / "selection.csv", [["step", "success_rate", "return_mean", "landing_error_median"], *rows], "w")
        return best[1], best[2]


    @torch.no_grad()
    def _deterministic_action(self, obs: np.ndarray) -> np.ndarray:
        return self.policy(torch.as_tensor(obs, dtype=torch.float32)).numpy()


def resume_changes(saved: RunConfig, wanted: RunConfig, run_dir: Path) -> dict[str, tuple]:
    """``{key: (saved, wanted)}`` of the train.* values a resume of ``run_dir`` changes; raises
    for a change a resume cannot make (anything but :data:`RESUMABLE_KEYS`)."""
    if (saved.algo, saved.agent, saved.env, saved.gym_env) != (wanted.algo, wanted.agent, wanted.env, wanted.gym_env):
        raise CheckpointError(f"the run in {run_dir} was trained with a different algorithm, agent or scenario config")
    changes = {f.name: (getattr(saved.train, f.name), getattr(wanted.train, f.name)) for f in dataclasses.fields(saved.train)
               if getattr(saved.train, f.name) != getattr(wanted.train, f.name)}
    fixed = [k for k in changes if k not in RESUMABLE_KEYS]
    if fixed:
        old, new = changes[fixed[0]]
        raise ConfigError(f"train.{fixed[0]}", f"the run in {run_dir} was trained with {old!r}, not {new!r}; "
                                               f"a resume may change only {', '.join('train.' + k for k in RESUMABLE_KEYS)}")
    return changes


def _crossed(prev: int, now: int, every: int) -> bool:
    return now // every > prev // every


def _write_rows(path: Path, rows: list, mode: str = "a") -> None:
    try:
        with open(path, mode, newline="") as f:
            csv.writer(f).writerows(rows)
    except OSError as e:
        raise WriteError(f"cannot write {path}: {e.strerror}") from None


def _truncate_csv(path: Path, step: int) -> None:
    """Drop rows logged after ``step`` (written after the checkpoint being resumed), and a last
    row that a kill cut short (no line end), whatever it holds."""
    if not path.exists():
        return
    text = path.read_text()
    lines = text.splitlines(keepends=True)
    if lines and not lines[-1].endswith("\n"):
        lines.pop()
    rows = list(csv.reader(lines))
    width = len(rows[0]) if rows else 0
    keep = rows[:1] + [r for r in rows[1:] if len(r) == width and r[0].isdigit() and int(r[0]) <= step]
    _write_rows(path, keep, "w")


def _check_buffer_memory(tc, obs_dim: int, act_dim: int) -> None:
    """Refuse a replay buffer that would not fit in this machine's memory, before allocating it."""
    rows = min(tc.buffer_size, tc.total_steps)  # the buffer never holds more than one row per env step
    need = rows * (4 * (2 * obs_dim + act_dim + 2) + 1)
    have = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    if need > have:
        raise ConfigError("train.buffer_size", f"{rows} transitions need {need / 2**30:.1f} GiB, more than this machine's {have / 2**30:.1f} GiB")

