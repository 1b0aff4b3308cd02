"""A training run's state in its run directory: ``checkpoint.pt`` written and resumed exactly,
``config.yaml``, and another run's agent as a start (``train.init_from``).

The loop (:class:`~softland.trainer.Trainer`) hands these functions its parts (agent, buffer,
env, generator, hooks, counters); they know nothing of the loop itself.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import yaml

from softland.checkpoint import CheckpointError, load_file, save_file, write_bytes_atomic, write_json
from softland.config import ConfigError, to_dict
from softland.hooks import write_rows
from softland.runconfig import RunConfig, from_mapping, with_resolved_kernel

CHECKPOINT_FORMAT = "softland-checkpoint"
RESUMABLE_KEYS = ("total_steps",)  # train.* keys a resume may change: extending a run


def write_config(run_dir: Path, cfg: RunConfig) -> None:
    write_bytes_atomic(run_dir / "config.yaml", [yaml.safe_dump(to_dict(cfg), sort_keys=False).encode()])


def save_checkpoint(run_dir: Path, cfg: RunConfig, agent, buffer, env, hooks, loop: dict) -> None:
    """Everything for an exact resume; ``loop``: the trainer's counters, generator state and observations."""
    save_file(run_dir / "checkpoint.pt", CHECKPOINT_FORMAT, {
        "config": to_dict(cfg), "agent": agent.state_dict(), "buffer": buffer.state_dict(),
        "env": env.state_dict(), "trainer": loop, "hooks": {h.name: h.state_dict() for h in hooks if h.name}})


def resume(run_dir: Path, cfg: RunConfig, agent, buffer, env, rng: np.random.Generator, hooks) -> dict:
    """Restore the agent, buffer, env, warm-up generator and hooks from ``run_dir``'s checkpoint for
    a resume with ``cfg``; returns the loop's ``step``, ``episodes``, ``update_credit``, ``wall_s``,
    ``evaluated_at`` and ``obs``. Logs the resume (and any train.* change) in ``resume.log``."""
    path = run_dir / "checkpoint.pt"
    ck = load_file(path, CHECKPOINT_FORMAT)
    try:
        saved = from_mapping(ck["config"] if isinstance(ck.get("config"), dict) else {})
    except ConfigError as e:
        raise CheckpointError(f"{path} was written by another softland version ({e}); start a new run") from None
    changes = resume_changes(saved, cfg, run_dir)
    step = ck["trainer"].get("step") if isinstance(ck.get("trainer"), dict) else None
    # before anything of the run is rewritten; a run of many landers ends past its own total (finished: nothing to do)
    if isinstance(step, int) and cfg.train.total_steps < step and cfg.train.total_steps != saved.train.total_steps:
        raise ConfigError("train.total_steps", f"{cfg.train.total_steps} is below the run's step {step}: "
                                               f"a resume can only go on (--steps {step} or more)")
    try:
        loop = _restore(ck, agent, buffer, env, rng, hooks, cfg.train.seed)
    except (KeyError, IndexError, TypeError, ValueError, RuntimeError, AttributeError) as e:
        raise CheckpointError(f"{path} is not a checkpoint this run can resume ({type(e).__name__}: "
                              f"{' '.join(str(e).split())[:200]}); start a new run") from None
    if changes:
        write_config(run_dir, cfg)
    note = "; ".join(f"train.{k}: {a!r} -> {b!r}" for k, (a, b) in changes.items()) or "no change"
    write_rows(run_dir / "resume.log", [[f"step {loop['step']}: resumed ({note})"]])
    return loop


def _restore(ck: dict, agent, buffer, env, rng: np.random.Generator, hooks, seed: int) -> dict:
    """The run's state from a checkpoint's payload: loaded into the objects given, the loop's returned."""
    agent.load_state_dict(ck["agent"])
    buffer.load_state_dict(ck["buffer"])
    t = ck["trainer"]
    loop = {"step": t["step"], "episodes": t["episodes"], "update_credit": t["update_credit"], "wall_s": t["wall_s"],
            "evaluated_at": t.get("evaluated_at")}  # absent from checkpoints written before it was kept
    rng.bit_generator.state = t["rng"]
    if ck["env"]["env"] is not None:
        env.load_state_dict(ck["env"])
        loop["obs"] = t["obs"]
    else:  # a Gymnasium env cannot be restored: episodes in flight restart, so no n-step window runs on past them
        loop["obs"], _ = env.reset(seed=seed + loop["step"])
        if len(buffer):
            buffer.end[(buffer.ptr - 1 - np.arange(env.num_envs)) % buffer.capacity] = True
    for hook in hooks:
        if hook.name in ck["hooks"]:
            hook.load_state_dict(ck["hooks"][hook.name])
    return loop


def init_agent_from(agent, cfg: RunConfig, run_dir: Path) -> None:
    """``train.init_from``: the networks, targets and optimiser moments of another run's last
    checkpoint, which must be the same algorithm with the same networks and observation and
    action sizes. This run keeps its own learning rates, its own SAC alpha (a learnt one is
    inherited), its own generator and an update count from 0. ``init_from.json`` says which.
    A relative ``init_from`` is a sibling of ``run_dir``; ``{seed}`` is this run's seed."""
    tc = cfg.train
    source = Path(tc.init_from.replace("{seed}", str(tc.seed))).expanduser()
    path = run_dir.resolve().parent / source / "checkpoint.pt"  # an absolute source stays itself
    if not path.is_file():
        raise ConfigError("train.init_from", f"no checkpoint at {path}: train that run first")
    ck = load_file(path, CHECKPOINT_FORMAT)
    source_cfg = ck.get("config", {})
    if source_cfg.get("algo") != cfg.algo:
        raise ConfigError("train.init_from", f"{path} is a {source_cfg.get('algo')!r} run; this run trains {cfg.algo!r}")
    own = agent.state_dict()
    lrs = {k: [g["lr"] for g in o.param_groups] for k, o in agent.optimizers().items()}
    try:
        agent.load_state_dict(ck["agent"])
    except (KeyError, RuntimeError, ValueError) as e:
        raise ConfigError("train.init_from", f"{path}: its agent does not fit this one ({' '.join(str(e).split())[:200]})") from None
    for k, o in agent.optimizers().items():
        for g, lr in zip(o.param_groups, lrs[k]):
            g["lr"] = lr
    agent.generator.set_state(own["generator"])
    agent.updates = 0
    if not getattr(cfg.agent, "autotune", True):  # a fixed alpha is this run's config, not the source's
        agent.load_extra_state(own["extra"])
    write_json(run_dir / "init_from.json", {"checkpoint": str(path.resolve()), "source_step": int(ck["trainer"]["step"])})


def another_run(run_dir: Path, cfg: RunConfig) -> str | None:
    """Why ``--resume`` of ``run_dir`` could not continue with ``cfg`` (its ``config.yaml`` is of another
    algorithm, agent, scenario or Gymnasium env, or unreadable); None where it could."""
    from softland.config import read_yaml

    try:
        saved = from_mapping(read_yaml(run_dir / "config.yaml"))
    except (ConfigError, OSError, ValueError):
        return "whose config.yaml cannot be read"
    if (saved.algo, saved.agent, saved.env, saved.gym_env) != (cfg.algo, cfg.agent, cfg.env, cfg.gym_env):
        return "of a run with another algorithm, agent or scenario"
    return None


def resume_changes(saved: RunConfig, wanted: RunConfig, run_dir: Path) -> dict[str, tuple]:
    """``{key: (saved, wanted)}`` of the train.* values a resume of ``run_dir`` changes; raises
    for a change a resume cannot make (anything but :data:`RESUMABLE_KEYS`)."""
    saved, wanted = with_resolved_kernel(saved), with_resolved_kernel(wanted)
    if saved.env is not None and wanted.env is not None and saved.env.sim.kernel != wanted.env.sim.kernel:
        raise ConfigError("env.sim.kernel", f"the run in {run_dir} was trained with the {saved.env.sim.kernel} kernel, not "
                                            f"{wanted.env.sim.kernel}; a resume runs the same kernel to stay exact")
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
