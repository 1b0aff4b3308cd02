"""The one training loop of every agent: collect -> store -> learn -> evaluate -> checkpoint.

    trainer = Trainer(load_run_config(algo="sac"), "runs/sac-seed0", hooks=[MyHook()])
    summary = trainer.run()                     # Ctrl-C stops at a checkpoint; resume=True goes on

What the run is trained on is a :class:`~softland.tasks.Task` (the lander, a Gymnasium env,
or an env object passed as ``env=``); logging, progress and model selection are hooks
(:mod:`softland.hooks`). A run directory holds ``config.yaml`` (resolved), ``checkpoint.pt``
(everything for an exact resume), ``policy.pt`` (the delivered policy) and what the hooks
write: ``episodes.csv`` and ``evals.csv`` (the curves of Fig. 5), ``tb/``, ``progress.json``,
and with ``train.selection`` ``policy_best.pt`` or ``candidates/`` and ``selection.csv``.
"""

from __future__ import annotations

import contextlib
import os
import signal
import threading
import time
from pathlib import Path

import numpy as np
import torch

from softland.agents import make_agent, resolve_device
from softland.agents.base import deterministic_actions
from softland.buffers import ReplayBuffer
from softland.checkpoint import CheckpointError, write_json
from softland.config import ConfigError
from softland.hooks import BestEvaluation, CsvLog, Episode, FreshSelection, Hook, Progress, RecentEpisodes, Tensorboard, deliver
from softland.runconfig import RunConfig, with_resolved_kernel
from softland.rundir import DirectoryLock
from softland.tasks import EnvTask, make_task
from softland.trainer_state import another_run, init_agent_from, resume, save_checkpoint, write_config

RUN_FILES = ("checkpoint.pt", "policy.pt", "episodes.csv")  # a fresh run refuses a directory holding any of them


class Trainer:
    """Train ``cfg`` into ``run_dir``; ``resume=True`` continues from its checkpoint exactly.

    ``env``: any batched env object (``num_envs``, ``obs_dim``, ``act_dim``, ``reset(seed)``,
    ``step(action)``; ``state_dict`` for exact resumes) instead of the configured one; it is
    evaluated on copies of itself. ``agent``: an agent object instead of ``cfg.algo``'s.
    ``hooks``: extra :class:`~softland.hooks.Hook` objects, called after the built-in ones.
    ``device``: where the networks learn (``cpu``, ``cuda``, ``auto``); not part of the config, since
    a run may resume on another device.
    ``plan_memo``: the precision task's plans, shared with other runs that fly the same landers (a
    :class:`~softland.optimal.PlanCache`: a study's trials of one seed start their episodes alike).
    """

    def __init__(self, cfg: RunConfig, run_dir: str | Path, resume: bool = False, progress: bool = True,
                 env=None, agent=None, hooks: tuple[Hook, ...] | list[Hook] = (), device: str = "cpu", plan_memo: dict | None = None):
        self.cfg, self.run_dir, self.resumed = with_resolved_kernel(cfg), Path(run_dir), resume
        self.device = resolve_device(device)  # before the lock: a bad device costs nothing
        self.lock = DirectoryLock(self.run_dir).acquire()  # refuses a directory another live process trains in
        try:
            self._build(progress, env, agent, hooks, plan_memo)
        except BaseException:
            if hasattr(self, "task"):
                self.task.close()  # its plan workers, if it has started them
            self.lock.release()
            raise

    def _build(self, progress: bool, env, agent, hooks, plan_memo) -> None:
        cfg, tc = self.cfg, self.cfg.train
        held = [name for name in RUN_FILES if (self.run_dir / name).exists()]
        if held and not self.resumed:
            other = another_run(self.run_dir, cfg)
            raise CheckpointError(f"{self.run_dir} already holds {', '.join(held)}" + (
                f" {other}: train into another directory (--run-dir)" if other else
                f": continue it with python -m softland.train --resume {self.run_dir}, or train into another directory"))
        torch.set_num_threads(tc.torch_threads)
        self.task = EnvTask(env) if env is not None else make_task(cfg, plan_memo)
        self.env = self.task.make_env(tc.num_envs)
        self.num_envs, obs_dim, act_dim = self.env.num_envs, self.env.obs_dim, self.env.act_dim
        _check_buffer_memory(tc, obs_dim, act_dim)
        self.agent = agent if agent is not None else make_agent(cfg.algo, obs_dim, act_dim, cfg.agent, seed=tc.seed, device=self.device)
        self._batch_device = getattr(self.agent, "device", torch.device("cpu"))  # an injected agent may live anywhere
        self.buffer = ReplayBuffer(obs_dim, act_dim, tc.buffer_size, seed=tc.seed + 2, n_step=tc.n_step, gamma=cfg.agent.gamma,
                                   num_envs=self.num_envs)
        self.rng = np.random.default_rng(tc.seed + 3)  # warm-up actions
        self.step = self.episodes = 0
        self.update_credit = 0.0
        self.wall_s = 0.0  # training wall-clock, summed over resumed attempts
        self.evaluated_at: int | None = None  # the step of the last in-training evaluation
        self.stop_requested = False
        recent = RecentEpisodes()
        self.selection = _make_selection(tc.selection, self.run_dir)
        self.hooks: list[Hook] = [CsvLog(self.run_dir, self.task.episode_fields), recent, Tensorboard(self.run_dir, recent),
                                  Progress(self.run_dir, recent, progress), *([self.selection] if self.selection else []), *hooks]
        self.recent = recent
        if self.resumed:
            loop = resume(self.run_dir, cfg, self.agent, self.buffer, self.env, self.rng, self.hooks)
            self.step, self.episodes, self.update_credit, self.wall_s = loop["step"], loop["episodes"], loop["update_credit"], loop["wall_s"]
            self.evaluated_at, self.obs = loop["evaluated_at"], loop["obs"]
        else:
            if tc.init_from is not None:
                init_agent_from(self.agent, cfg, self.run_dir)
            self.obs, _ = self.env.reset(seed=tc.seed)
            write_config(self.run_dir, cfg)

    # ---------------------------------------------------------------- the loop
    def run(self) -> dict:
        """Train to ``train.total_steps`` (or until :meth:`request_stop`); deliver ``policy.pt``."""
        tc = self.cfg.train
        with self._running():
            while self.step < tc.total_steps and not self.stop_requested:
                prev = self.step
                self.collect()
                self.learn()
                self._emit("on_step")
                if tc.eval_every and (_crossed(prev, self.step, tc.eval_every) or self.step >= tc.total_steps):
                    self.evaluate()  # every eval_every steps, and the policy it delivers
                if tc.checkpoint_every and _crossed(prev, self.step, tc.checkpoint_every):
                    self.save_checkpoint()
            if tc.eval_every and self.step >= tc.total_steps and self.evaluated_at != self.step and not self.stop_requested:
                self.evaluate()  # a run stopped just before its end and resumed to that step: its delivered policy's evaluation
            self.save_checkpoint()
            return self._finish()

    def collect(self) -> None:
        """One batched env step: act (uniformly at random during warm-up, unless the agent came
        from another run: then it acts from the start), store, count episodes."""
        tc = self.cfg.train
        if self.step < tc.warmup_steps and tc.init_from is None:
            action = self.rng.uniform(-1.0, 1.0, size=(self.num_envs, self.env.act_dim)).astype(np.float32)
        else:
            action = self.agent.act(self.obs)
        next_obs, reward, terminated, truncated, info = self.env.step(action)
        done = terminated | truncated
        real_next = np.where(done[:, None], info["final_obs"], next_obs) if done.any() else next_obs
        self.buffer.add(self.obs, action, reward, real_next, terminated, truncated)
        self.obs = next_obs
        self.step += self.num_envs
        for i in np.flatnonzero(done):
            self.episodes += 1
            self._emit("on_episode_end", Episode(self.step, self.episodes, float(info["episode_return"][i]), int(info["episode_length"][i]),
                                                 self.task.landed(info, i), self.task.episode_values(info, i)))

    def learn(self) -> None:
        """``train.updates_per_step`` gradient updates per env step once the warm-up is over."""
        tc = self.cfg.train
        if self.step < tc.warmup_steps:
            return
        self.update_credit += self.num_envs * tc.updates_per_step
        metrics = None
        while self.update_credit >= 1.0:
            metrics = self.agent.update(self.buffer.sample(self.cfg.agent.batch_size).to(self._batch_device))
            self.update_credit -= 1.0
        if metrics is not None:
            self._emit("on_update", metrics)

    def evaluate(self):
        """A deterministic evaluation on the fixed landers of ``train.eval_seed``."""
        tc = self.cfg.train
        evaluation = self.task.evaluate(self.act_deterministic, tc.eval_episodes, tc.eval_seed)
        self.evaluated_at = self.step
        self._emit("on_evaluate", evaluation)
        return evaluation

    def act_deterministic(self, obs: np.ndarray) -> np.ndarray:
        return deterministic_actions(self.agent.actor, obs)

    def request_stop(self) -> None:
        """Stop after the current step, with a checkpoint (what Ctrl-C does); ``resume`` goes on."""
        self.stop_requested = True

    def _finish(self) -> dict:
        summary = {"step": self.step, "episodes": self.episodes, "finished": False, "wall_s": self.wall_s,
                   "recent_return": self.recent.values()["ep_rew_mean"], "recent_success": self.recent.values()["success_rate"]}
        finished = self.step >= self.cfg.train.total_steps and not self.stop_requested
        chosen = (self.selection.choose(self) if self.selection else (self.step, None)) if finished else None
        if chosen is None:  # interrupted: the current policy, so that the run can be evaluated as it stands
            self.save_policy(self.run_dir / "policy.pt")
            return summary
        step, path = chosen
        if path is None:
            self.save_policy(self.run_dir / "policy.pt")
        else:
            self.save_policy(self.run_dir / "policy_last.pt")
            deliver(path, self.run_dir)
            summary["policy_step"] = step
        summary["finished"] = True
        write_json(self.run_dir / "summary.json", summary)
        self._emit("on_finish", summary)
        return summary

    @contextlib.contextmanager
    def _running(self):
        """Around a run: the directory lock, Ctrl-C as a stop request, the hooks' start and close."""
        self.lock.acquire()
        old_handler = None
        if threading.current_thread() is threading.main_thread():
            old_handler = signal.signal(signal.SIGINT, lambda signum, frame: self.request_stop())
        self._clock = (time.perf_counter(), self.wall_s)
        try:
            self._emit("on_start")
            yield
        finally:
            with contextlib.ExitStack() as stack:  # every one of these runs, whatever raises
                stack.callback(self.lock.release)
                stack.callback(self.task.close)
                if old_handler is not None:
                    stack.callback(signal.signal, signal.SIGINT, old_handler)
                for hook in self.hooks:
                    stack.callback(hook.close)

    def _emit(self, event: str, *args) -> None:
        for hook in self.hooks:
            getattr(hook, event)(self, *args)

    # ---------------------------------------------------------------- files
    def save_policy(self, path: Path) -> None:
        from softland.policy import save_policy

        meta = self.task.policy_metadata()
        save_policy(self.agent.actor, self.cfg.algo, self.cfg.agent, self.env.obs_dim, self.env.act_dim,
                    meta["scenario"], meta["gym_env"], path)

    def save_checkpoint(self) -> None:
        self.wall_s = self._clock[1] + time.perf_counter() - self._clock[0]
        self._emit("on_checkpoint")
        loop = {"step": self.step, "episodes": self.episodes, "update_credit": self.update_credit, "wall_s": self.wall_s,
                "rng": self.rng.bit_generator.state, "obs": self.obs, "evaluated_at": self.evaluated_at}
        save_checkpoint(self.run_dir, self.cfg, self.agent, self.buffer, self.env, self.hooks, loop)


def _make_selection(selection, run_dir: Path) -> BestEvaluation | FreshSelection | None:
    """The hook that chooses the delivered policy (``train.selection.mode``); None: the last one."""
    if selection.mode == "best_eval":
        return BestEvaluation(run_dir)
    if selection.mode == "fresh":
        return FreshSelection(run_dir, selection.episodes)
    return None


def _crossed(prev: int, now: int, every: int) -> bool:
    return now // every > prev // every


def _check_buffer_memory(tc, obs_dim: int, act_dim: int) -> None:
    """Refuse a replay buffer that would not fit in this machine's memory, before allocating it."""
    rows = tc.buffer_size  # allocated whole at the start, however few steps the run takes
    need = rows * (4 * (2 * obs_dim + act_dim + 2) + 1)
    have = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    if need > have:
        raise ConfigError("train.buffer_size", f"{rows} transitions need {need / 2**30:.1f} GiB, more than this machine's {have / 2**30:.1f} GiB")
