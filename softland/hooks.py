"""Features of a training run as hooks on the loop's events (Stable-Baselines3's callbacks).

The loop in :mod:`softland.trainer` calls, on every hook in order::

    on_start(trainer)                      before the first step (also after a resume)
    on_episode_end(trainer, episode)       an :class:`Episode` ended
    on_update(trainer, metrics)            after the gradient updates of a step
    on_step(trainer)                       after each batched env step and its updates
    on_evaluate(trainer, evaluation)       an in-training :class:`~softland.tasks.Evaluation`
    on_checkpoint(trainer)                 just before the checkpoint is written
    on_finish(trainer, summary)            the run reached its last step and delivered policy.pt

A hook that keeps state across a resume returns it from ``state_dict`` (plain data) and
takes it back in ``load_state_dict``; the checkpoint stores it under the hook's ``name``.
The built-in hooks write the run directory's logs; a user's hooks come after them.
"""

from __future__ import annotations

import csv
import io
import shutil
import time
import warnings
from collections import deque
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from softland.checkpoint import CheckpointError, WriteError, write_bytes_atomic, write_json
from softland.config import to_dict

EVAL_FIELDS = ["step", "success_rate", "return_mean", "landing_error_median"]


@dataclass(frozen=True)
class Episode:
    """One finished training episode."""

    step: int  # env steps after the step it ended in
    index: int  # 1-based count of finished episodes
    episode_return: float
    length: int
    landed: bool | None  # None where the task has no success
    values: list  # the task's episode_fields


class Hook:
    """Does nothing; override the events a feature needs."""

    name: str = ""

    def on_start(self, trainer) -> None: ...
    def on_episode_end(self, trainer, episode: Episode) -> None: ...
    def on_update(self, trainer, metrics: dict) -> None: ...
    def on_step(self, trainer) -> None: ...
    def on_evaluate(self, trainer, evaluation) -> None: ...
    def on_checkpoint(self, trainer) -> None: ...
    def on_finish(self, trainer, summary: dict) -> None: ...
    def close(self) -> None:
        """Release what the hook holds (files, bars); called when ``run`` returns, finished or not."""

    def state_dict(self) -> dict:
        return {}

    def load_state_dict(self, state: dict) -> None: ...


def write_rows(path: Path, rows: list, mode: str = "a") -> None:
    try:
        with open(path, mode, newline="") as f:
            csv.writer(f).writerows(rows)
    except OSError as e:
        raise WriteError(f"cannot write {path}: {e.strerror}") from None


def truncate_csv(path: Path, step: int) -> None:
    """Drop rows logged after ``step`` (written after the checkpoint being resumed), and a last
    row that a kill cut short (no line end), whatever it holds."""
    if not path.exists():
        return
    lines = path.read_text().splitlines(keepends=True)
    if lines and not lines[-1].endswith("\n"):
        lines.pop()
    rows = list(csv.reader(lines))
    width = len(rows[0]) if rows else 0
    keep = rows[:1] + [r for r in rows[1:] if len(r) == width and r[0].isdigit() and int(r[0]) <= step]
    text = io.StringIO()
    csv.writer(text).writerows(keep)
    write_bytes_atomic(path, [text.getvalue().encode()])  # a kill now leaves the old file, never half of it


class CsvLog(Hook):
    """``episodes.csv`` (every training episode: the curves of Fig. 5) and ``evals.csv``.

    Episode rows are held until the next checkpoint, so the file never runs ahead of what a
    resume restores; rows past the checkpoint (a kill) are dropped on resume."""

    name = "csv"

    def __init__(self, run_dir: Path, episode_fields: tuple[str, ...]):
        self.episodes_csv, self.evals_csv = run_dir / "episodes.csv", run_dir / "evals.csv"
        self.header = ["step", "episode", "return", "length", *episode_fields]
        self.pending: list[list] = []

    def on_start(self, trainer) -> None:
        if trainer.step == 0 and not trainer.resumed:
            write_rows(self.episodes_csv, [self.header], "w")
            write_rows(self.evals_csv, [EVAL_FIELDS], "w")
        else:
            for path, header in ((self.episodes_csv, self.header), (self.evals_csv, EVAL_FIELDS)):
                if path.exists() and path.stat().st_size > 0:
                    truncate_csv(path, trainer.step)
                else:  # deleted since: its rows up to the checkpoint are gone, but it starts again with its header
                    warnings.warn(f"softland: {path} is missing; it starts again at step {trainer.step}, with its header", stacklevel=2)
                    write_rows(path, [header], "w")

    def on_episode_end(self, trainer, episode: Episode) -> None:
        self.pending.append([episode.step, episode.index, episode.episode_return, episode.length, *episode.values])

    def on_evaluate(self, trainer, evaluation) -> None:
        write_rows(self.evals_csv, [[trainer.step, evaluation.success_rate, evaluation.mean_return, evaluation.landing_error_median]])

    def on_checkpoint(self, trainer) -> None:
        write_rows(self.episodes_csv, self.pending)
        self.pending = []


class RecentEpisodes(Hook):
    """The mean return, length and success of the latest 100 episodes, the warm-up's random ones
    included (as Stable-Baselines3 counts them), logged under SB3's names ``rollout/ep_rew_mean``,
    ``ep_len_mean`` and ``success_rate``; and the logging clock: ``due`` after a step that crosses a
    multiple of ``train.log_every``, and after the run's last, with ``fps``, the env steps per second
    since the last such step."""

    name = "recent"

    def __init__(self, window: int = 100):
        self.window: deque = deque(maxlen=window)
        self.due, self.fps = False, None

    def on_start(self, trainer) -> None:
        self.clock = (time.perf_counter(), trainer.step)

    def on_step(self, trainer) -> None:
        every, total = trainer.cfg.train.log_every, trainer.cfg.train.total_steps
        # and at the run's last step, so that a run shorter than log_every logs too
        self.due = trainer.step // every > (trainer.step - trainer.num_envs) // every or trainer.step >= total > trainer.step - trainer.num_envs
        if self.due:
            now = time.perf_counter()
            self.fps = (trainer.step - self.clock[1]) / max(now - self.clock[0], 1e-9)
            self.clock = (now, trainer.step)

    def on_episode_end(self, trainer, episode: Episode) -> None:
        self.window.append((episode.episode_return, episode.length, episode.landed))

    def values(self) -> dict:
        if not self.window:
            return {"ep_rew_mean": None, "ep_len_mean": None, "success_rate": None}
        rets, lens, landed = zip(*self.window)
        return {"ep_rew_mean": float(np.mean(rets)), "ep_len_mean": float(np.mean(lens)),
                "success_rate": None if landed[0] is None else float(np.mean(landed))}

    def state_dict(self) -> dict:
        return {"window": list(self.window)}

    def load_state_dict(self, state: dict) -> None:
        self.window.extend(tuple(w) for w in state["window"])


class Tensorboard(Hook):
    """Scalars under Stable-Baselines3's names (``rollout/``, ``train/``, ``eval/``, ``time/fps``),
    the lander's extras beside them (``rollout/reward_*``, ``eval/landing_error_median``), and
    the resolved config as text."""

    name = "tensorboard"

    def __init__(self, run_dir: Path, recent: RecentEpisodes):
        self.dir, self.recent, self.writer = run_dir / "tb", recent, None
        self.metrics: dict = {}

    def on_start(self, trainer) -> None:
        import yaml
        from torch.utils.tensorboard import SummaryWriter

        self.writer = SummaryWriter(str(self.dir), purge_step=trainer.step if trainer.step else None)
        if trainer.step == 0:
            self.writer.add_text("config", "```yaml\n" + yaml.safe_dump(to_dict(trainer.cfg), sort_keys=False) + "```", 0)

    def on_episode_end(self, trainer, episode: Episode) -> None:
        for name, value in zip(trainer.task.episode_fields, episode.values):
            if name.startswith("reward_"):
                self.writer.add_scalar(f"rollout/{name}", value, episode.step)

    def on_update(self, trainer, metrics: dict) -> None:
        self.metrics = metrics

    def on_step(self, trainer) -> None:
        if not self.recent.due:
            return
        self.writer.add_scalar("time/fps", self.recent.fps, trainer.step)
        for k, v in self.recent.values().items():
            if v is not None:
                self.writer.add_scalar(f"rollout/{k}", v, trainer.step)
        for k, t in self.metrics.items():
            self.writer.add_scalar(f"train/{k}", float(t), trainer.step)
        if self.metrics:  # SB3's one learning rate is the policy's: the actor's; the critics' beside it
            opts = trainer.agent.optimizers()
            for tag, name in (("learning_rate", "actor_opt"), ("critic_learning_rate", "critic_opt")):
                if name in opts:  # (an agent of the user's may name its optimisers otherwise)
                    self.writer.add_scalar(f"train/{tag}", opts[name].param_groups[0]["lr"], trainer.step)

    def on_evaluate(self, trainer, evaluation) -> None:
        self.writer.add_scalar("eval/mean_reward", evaluation.mean_return, trainer.step)
        if evaluation.mean_length is not None:
            self.writer.add_scalar("eval/mean_ep_length", evaluation.mean_length, trainer.step)
        if evaluation.success_rate is not None:
            self.writer.add_scalar("eval/success_rate", evaluation.success_rate, trainer.step)
        if evaluation.landing_error_median is not None:
            self.writer.add_scalar("eval/landing_error_median", evaluation.landing_error_median, trainer.step)

    def close(self) -> None:
        if self.writer is not None:
            self.writer.close()
            self.writer = None


class Progress(Hook):
    """A tqdm bar with the recent return and success, and ``progress.json`` for whoever watches
    the run from outside (the study runner), written at each log step and each checkpoint (so a
    stopped run's file names the step it stopped at)."""

    name = "progress"

    def __init__(self, run_dir: Path, recent: RecentEpisodes, enabled: bool):
        self.path, self.recent, self.enabled, self.bar = run_dir / "progress.json", recent, enabled, None

    def on_start(self, trainer) -> None:
        from tqdm import tqdm

        self.bar = tqdm(total=trainer.cfg.train.total_steps, initial=trainer.step, unit="step", disable=not self.enabled, dynamic_ncols=True)

    def on_step(self, trainer) -> None:
        self.bar.update(trainer.num_envs)
        if not self.recent.due:
            return
        v = self.recent.values()
        postfix = {"ep": trainer.episodes}
        if v["ep_rew_mean"] is not None:
            postfix["ret"] = f"{v['ep_rew_mean']:.1f}"
        if v["success_rate"] is not None:
            postfix["success"] = f"{v['success_rate']:.0%}"
        self.bar.set_postfix(postfix, refresh=False)
        self._write(trainer)

    def on_checkpoint(self, trainer) -> None:
        self._write(trainer)

    def _write(self, trainer) -> None:
        write_json(self.path, {"step": trainer.step, "total_steps": trainer.cfg.train.total_steps, "episodes": trainer.episodes,
                               "steps_per_s": self.recent.fps, **self.recent.values()})

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None


class BestEvaluation(Hook):
    """``train.selection.mode: best_eval``: keeps ``policy_best.pt``, the policy of the best
    in-training evaluation (success, then mean return), and delivers it."""

    name = "best_eval"

    def __init__(self, run_dir: Path):
        self.path, self.best = run_dir / "policy_best.pt", None  # best: (score, step)

    def on_evaluate(self, trainer, evaluation) -> None:
        if self.best is None or evaluation.score > tuple(self.best[0]):
            self.best = (evaluation.score, trainer.step)
            trainer.save_policy(self.path)

    def choose(self, trainer) -> tuple[int, Path] | None:
        return self.best[1], self.path

    def state_dict(self) -> dict:
        return {"best": self.best}

    def load_state_dict(self, state: dict) -> None:
        self.best = state["best"]


class FreshSelection(Hook):
    """``train.selection.mode: fresh``: keeps every evaluation's policy in ``candidates/``; after
    the last step each flies ``selection.episodes`` landers of SeedSequence(eval_seed + 1) and
    the best (success, then return) is delivered; ``selection.csv`` lists them.

    The in-training evaluations fly the same few landers every time, so the best of many of
    them is partly the policy that suits those landers; one larger set that no evaluation has
    seen ranks the candidates without that bias."""

    name = "fresh"

    def __init__(self, run_dir: Path, episodes: int):
        self.dir, self.csv, self.episodes = run_dir / "candidates", run_dir / "selection.csv", episodes

    def on_evaluate(self, trainer, evaluation) -> None:
        trainer.save_policy(self.dir / f"step{trainer.step:08d}.pt")

    def choose(self, trainer) -> tuple[int, Path] | None:
        """The step and file of the best candidate; None if a stop was requested meanwhile."""
        from softland.policy import load_policy

        rows, best = [], None
        candidates = sorted(self.dir.glob("step*.pt"))
        if not candidates:
            raise CheckpointError(f"{self.dir} holds no candidate policies to choose from")
        for path in candidates:
            if trainer.stop_requested:
                return None
            step = int(path.stem[4:])
            ev = trainer.task.evaluate(load_policy(path), self.episodes, trainer.cfg.train.eval_seed + 1)
            rows.append([step, ev.success_rate, ev.mean_return, ev.landing_error_median])
            if best is None or ev.score > best[0]:
                best = (ev.score, step, path)
        write_rows(self.csv, [EVAL_FIELDS, *rows], "w")
        return best[1], best[2]


def deliver(chosen: Path, run_dir: Path) -> None:
    """Copy the chosen policy file to ``policy.pt`` atomically."""
    tmp = run_dir / "policy.pt.tmp"
    shutil.copyfile(chosen, tmp)
    tmp.replace(run_dir / "policy.pt")
