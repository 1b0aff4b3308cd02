"""A training run's config: algorithm, agent (Tables 2-4), trainer and scenario, from one YAML.

    algo: sac
    agent: {alpha: 0.05, ...}            # the algorithm's config dataclass
    train: {total_steps: 100000, ...}    # TrainConfig
    env: scenarios/paper.yaml            # the lander: a scenario file (relative to this YAML) or an inline mapping
    gym_env: Pendulum-v1                 # or, instead of env, a Gymnasium id with Box spaces

``--set agent.batch_size=256`` style overrides apply to the resolved mapping, so
``--set env.wind.enabled=false`` reaches into the scenario.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Literal

from softland.agents import ALGORITHMS
from softland.config import EXPERIMENTS_DIR, ConfigError, apply_overrides, check, check_bounds, find_config, from_dict, read_yaml
from softland.scenario import ScenarioConfig, inline_dispersions

MAX_SEED = 2**32 - 1  # what every generator accepts, with room for the offsets seed + k of the trainer


@dataclass(frozen=True)
class SelectionConfig:
    """Which policy ``policy.pt`` holds: the ``last``; the ``best_eval`` of the in-training
    evaluations (success, then return); or, ``fresh``, the best of every evaluation's policy on
    ``episodes`` landers of their own, which no evaluation has seen."""

    mode: Literal["last", "best_eval", "fresh"] = "last"
    episodes: int = 0  # fresh: landers each evaluated policy flies after the last step

    def __post_init__(self):
        check((self.mode == "fresh") == (self.episodes > 0), "episodes",
              f"fresh selection needs episodes >= 1, the other modes none; got mode {self.mode!r}, episodes {self.episodes}")
        check_bounds(self, episodes=(0, 10**6))


@dataclass(frozen=True)
class TrainConfig:
    total_steps: int = 100_000  # env steps (all envs together)
    num_envs: int = 1  # landers collected in one batch
    warmup_steps: int = 5_000  # no updates before this; uniform random actions (the inherited agent's with init_from)
    updates_per_step: float = 1.0  # gradient updates per env step
    n_step: int = 1  # n-step returns in the critics' targets (1: Eqs. 15, 16, 25 as printed)
    buffer_size: int = 1_000_000  # D, Tables 2-4
    eval_every: int = 10_000  # env steps between deterministic evaluations, and one at the last step (0: none)
    eval_episodes: int = 20
    eval_seed: int = 1_000_003  # evaluation landers, disjoint from training seeds
    selection: SelectionConfig = field(default_factory=SelectionConfig)
    checkpoint_every: int = 10_000  # env steps between checkpoints (0: only at the end)
    log_every: int = 1_000  # env steps between tensorboard scalars
    torch_threads: int = 1  # small networks run fastest on one thread per process
    plan_workers: int = 0  # precision task: processes that solve the landers' next plans while they fly (0: each reset solves its own)
    seed: int = 0
    # fine-tuning: start from the agent (networks, targets, optimisers) of the run directory here,
    # relative to the directory holding this run's (a sibling run: "sac-precision-seed{seed}");
    # "{seed}" becomes train.seed. The replay buffer starts empty and the inherited agent fills it
    # through warmup_steps (no updates, no random actions).
    init_from: str | None = None

    def __post_init__(self):
        check(self.total_steps >= 1, "total_steps", "must be >= 1")
        check(self.init_from is None or (isinstance(self.init_from, str) and self.init_from.replace("{seed}", "").count("{") == 0
                                         and self.init_from.strip() != ""),
              "init_from", f"must be a run directory, with at most '{{seed}}' in it; got {self.init_from!r}")
        check(self.num_envs >= 1, "num_envs", "must be >= 1")
        check(self.warmup_steps >= 0, "warmup_steps", "must be >= 0")
        check(self.updates_per_step > 0, "updates_per_step", "must be > 0")
        check(self.n_step >= 1, "n_step", f"must be >= 1, got {self.n_step}")
        check(self.buffer_size >= self.num_envs, "buffer_size", f"must hold one step of every env (num_envs {self.num_envs}), got {self.buffer_size}")
        check(self.eval_every >= 0, "eval_every", "must be >= 0")
        check(self.eval_episodes >= 1, "eval_episodes", "must be >= 1")
        check(self.selection.mode == "last" or self.eval_every > 0, "selection.mode",
              f"{self.selection.mode} chooses among evaluated policies: eval_every must be >= 1, got {self.eval_every}")
        check(self.checkpoint_every >= 0, "checkpoint_every", "must be >= 0")
        check(self.log_every >= 1, "log_every", "must be >= 1")
        check(self.torch_threads >= 1, "torch_threads", "must be >= 1")
        check(self.plan_workers >= 0, "plan_workers", "must be >= 0")
        check_bounds(self, total_steps=(1, 10**10), num_envs=(1, 100_000), warmup_steps=(0, 10**10), updates_per_step=(0.0, 100.0),
                     n_step=(1, 1000), buffer_size=(1, 10**9), eval_episodes=(1, 10**6),
                     torch_threads=(1, 1024), plan_workers=(0, 64), seed=(0, MAX_SEED - 16), eval_seed=(0, MAX_SEED - 16))


@dataclass(frozen=True)
class RunConfig:
    """What to train (``algo``, ``agent``), how (``train``) and on what: the lander ``env``, or,
    with ``env`` None, the Gymnasium env ``gym_env``."""

    algo: str
    agent: Any  # DDPGConfig | TD3Config | SACConfig
    train: TrainConfig = field(default_factory=TrainConfig)
    env: ScenarioConfig | None = field(default_factory=ScenarioConfig)
    gym_env: str | None = None


def check_gym_id(env_id) -> None:
    """Refuse a Gymnasium id that is not a string or not registered, before any work."""
    if not isinstance(env_id, str):
        raise ConfigError("gym_env", f"expected a Gymnasium id string, got {env_id!r}")
    try:
        import gymnasium as gym
    except ImportError:
        raise ConfigError("gym_env", "needs Gymnasium: pip install 'softland-rl[gym]'") from None
    try:
        gym.spec(env_id)
    except gym.error.Error as e:
        raise ConfigError("gym_env", f"no Gymnasium env {env_id!r} ({' '.join(str(e).split())})") from None


def resolve(data: dict, base_dir: Path) -> dict:
    """Inline the scenario file named by ``env`` (relative to ``base_dir``)."""
    data = dict(data)
    env = data.get("env")
    if isinstance(env, str):
        try:
            path = find_config(env, "scenario", base_dir)  # beside the run config, else a shipped scenario (scenarios/precision)
            data["env"] = read_yaml(path)
        except ConfigError as e:
            raise ConfigError("env", e.message) from None
        data["env"] = inline_dispersions(data["env"], path.parent, "env.dispersions")
    elif isinstance(env, dict):
        data["env"] = inline_dispersions(env, base_dir, "env.dispersions")
    return data


def from_mapping(data: dict) -> RunConfig:
    """Typed RunConfig from a resolved mapping; errors name the dotted key."""
    if not isinstance(data, dict):
        raise ConfigError("", "run config must be a mapping")
    unknown = [k for k in data if k not in ("algo", "agent", "train", "env", "gym_env")]
    if unknown:
        raise ConfigError(unknown[0], "unknown key (known keys: algo, agent, train, env, gym_env)")
    algo = data.get("algo")
    if not isinstance(algo, str) or algo not in ALGORITHMS:
        raise ConfigError("algo", f"must be one of {sorted(ALGORITHMS)}, got {algo!r}")
    gym_env = data.get("gym_env")
    if gym_env is not None:
        check_gym_id(gym_env)
        check(data.get("env") is None, "env", f"a run trains on the lander (env) or on a Gymnasium env (gym_env {gym_env!r}), not both")
    cfg = RunConfig(
        algo=algo,
        agent=from_dict(ALGORITHMS[algo].config, data.get("agent"), "agent"),
        train=from_dict(TrainConfig, data.get("train"), "train"),
        env=None if gym_env is not None else from_dict(ScenarioConfig, inline_dispersions(data.get("env"), Path.cwd(), "env.dispersions"), "env"),
        gym_env=gym_env,
    )
    if cfg.train.plan_workers and (cfg.env is None or cfg.env.reference.mode != "optimal"):
        raise ConfigError("train.plan_workers", "solves precision plans, and this run's env has none (only env.reference.mode: optimal has)")
    return cfg


def default_config(algo: str, paper: bool = False) -> Path:
    """``experiments/{algo}-tuned.yaml``, the config of the algorithm's tuned row, or with ``paper``
    ``experiments/{algo}.yaml``, Tables 2-4 as printed."""
    return EXPERIMENTS_DIR / (f"{algo}.yaml" if paper else f"{algo}-tuned.yaml")


def load_run_config(path: str | Path | None = None, overrides: list[str] = (), algo: str | None = None, paper: bool = False) -> RunConfig:
    """Load ``path`` (default :func:`default_config`), apply ``key=value`` overrides."""
    if path is None:
        if algo is None:
            raise ConfigError("algo", "give a config file or an algorithm")
        path = default_config(algo, paper)
    path = find_config(path, "run config")  # a file, or a shipped config by name (sac-precision)
    data = resolve(read_yaml(path), path.parent)
    if algo is not None:
        if data.get("algo", algo) != algo:
            raise ConfigError("algo", f"--algo {algo} disagrees with {path}'s algo: {data['algo']}")
        data["algo"] = algo
    return from_mapping(apply_overrides(data, list(overrides)))



def with_resolved_kernel(cfg: RunConfig) -> RunConfig:
    """``cfg`` with ``env.sim.kernel`` the kernel this machine runs it with ("auto" resolved): what a
    run records in its config.yaml, and what its resume must run again to stay bit-exact."""
    from softland.env.vector import resolve_kernel, with_kernel

    return cfg if cfg.env is None else replace(cfg, env=with_kernel(cfg.env, resolve_kernel(cfg.env.sim.kernel)))
