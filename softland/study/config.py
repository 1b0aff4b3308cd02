"""A study as config, and its plan: the study YAML's rows and seeds made into one
:class:`TrialSpec` per (trial, seed), every run config validated before any work.

A spec is plain, picklable data (the resolved run config, the scenarios as data), so a spawned
process or a Ray task runs it with no file of the study's.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path

from softland.config import (
    EXPERIMENTS_DIR,
    ConfigError,
    apply_overrides,
    check,
    check_bounds,
    check_plain_name,
    find_config,
    from_dict,
    outputs_base,
    read_yaml,
    to_dict,
)
from softland.runconfig import MAX_SEED


@dataclass(frozen=True)
class TrialEntry:
    """A row of the study: a learning run config, or a classical ``controller``."""

    name: str
    config: str | None = None  # run config YAML relative to the study file
    controller: str | None = None  # a classical controller of softland.evaluate.CONTROLLERS, evaluated once
    overrides: tuple[str, ...] = ()

    def __post_init__(self):
        check_plain_name(self.name, "name")  # it names the trial's run, record and policy files
        check((self.config is None) != (self.controller is None), "config", "give exactly one of config and controller")
        from softland.evaluate import CONTROLLERS

        check(self.controller in (None, *CONTROLLERS), "controller", f"one of {', '.join(CONTROLLERS)}, got {self.controller!r}")


@dataclass(frozen=True)
class QuickProfile:
    seeds: tuple[int, ...] = (0,)
    eval_episodes: int = 10
    runs_dir: str = "../runs/quick"
    results_dir: str = "../runs/quick/results"
    overrides: tuple[str, ...] = ()


@dataclass(frozen=True)
class StudyConfig:
    name: str
    trials: tuple[TrialEntry, ...]
    seeds: tuple[int, ...] = (0, 1, 2)
    workers: int = 2
    runs_dir: str = "../runs/study"
    results_dir: str = "../results"
    eval_episodes: int = 100
    eval_seed: int = 20211201
    tracking_scenario: str = "scenarios/velocity_tracking.yaml"
    overrides: tuple[str, ...] = ()
    quick: QuickProfile = field(default_factory=QuickProfile)

    def __post_init__(self):
        check(len(self.trials) > 0, "trials", "need at least one trial")
        check(len(self.seeds) > 0, "seeds", "need at least one seed")
        check(self.workers >= 1, "workers", "must be >= 1")
        check(self.eval_episodes >= 1, "eval_episodes", "must be >= 1")
        check_bounds(self, seeds=(0, MAX_SEED - 16), eval_seed=(0, MAX_SEED), eval_episodes=(1, 10**6), workers=(1, 1024))
        names = [t.name for t in self.trials]
        check(len(set(names)) == len(names), "trials", f"trial names must be unique, got {names}")


def load_study(path: str | Path, quick: bool = False) -> tuple[StudyConfig, Path]:
    """(the study, the folder its trial configs are relative to); a file, or a shipped study by name
    (``paper``), whose runs and results then go under the working directory (:func:`outputs_base`)."""
    found = find_config(str(path), "study")
    study = from_dict(StudyConfig, read_yaml(found))
    if quick:
        q = study.quick
        study = replace(study, seeds=q.seeds, eval_episodes=q.eval_episodes, runs_dir=q.runs_dir,
                        results_dir=q.results_dir, overrides=study.overrides + q.overrides)
    out = outputs_base(path, found)
    study = replace(study, runs_dir=str((out / study.runs_dir).resolve()), results_dir=str((out / study.results_dir).resolve()))
    return study, found.resolve().parent


@dataclass(frozen=True)
class TrialSpec:
    """One (trial, seed) of a study as plain, picklable data: what :func:`softland.study.trial.run_trial` needs."""

    name: str
    seed: int
    run_dir: str  # scratch: checkpoints, tensorboard
    record_dir: str  # results/trials/NAME-seedK: committed
    policy_path: str  # results/policies/NAME_seedK.pt
    config: dict | None  # the resolved run config; None for a classical controller
    controller: str | None  # a classical controller of softland.evaluate.CONTROLLERS, or None for a learning trial
    scenario: dict  # the scenario its policy is evaluated on
    tracking_scenario: dict  # Fig. 6's scenario (data, so that a remote worker needs no files)
    eval_episodes: int
    eval_seed: int

    @property
    def total_steps(self) -> int:
        return self.config["train"]["total_steps"] if self.config else 0


def _check_controller(entry: TrialEntry, scenario) -> None:
    """The trial's controller built for one lander of ``scenario``: one it cannot fly is refused now, not in a worker."""
    from softland.evaluate import check_controller

    try:
        check_controller(entry.controller, scenario)
    except ConfigError as e:
        raise ConfigError(f"trials.{entry.name}.controller", str(e)) from None
    except ImportError:  # lcvx without the optimal extra: its flight says so, and a report from its record needs none
        pass


def plan_trials(study: StudyConfig, base: Path) -> list[TrialSpec]:
    """The (trial, seed) specs of a study, every config validated now, not in a worker."""
    from softland.runconfig import from_mapping, resolve
    from softland.scenario import ScenarioConfig, load_scenario

    specs = []
    tracking_path = base / study.tracking_scenario  # Fig. 6's scenario: beside the study, else the packaged one
    tracking = to_dict(load_scenario(tracking_path if tracking_path.exists() else EXPERIMENTS_DIR / study.tracking_scenario))
    for entry in study.trials:
        for seed in study.seeds[:1] if entry.controller else study.seeds:
            if entry.controller:  # a controller flies the paper scenario, changed only by env.* overrides
                bad = [o for o in entry.overrides if not o.startswith("env.")]
                check(not bad, f"trials.{entry.name}.overrides", f"a controller trial takes only env.* overrides, got {bad}")
                env_overrides = [o for o in (*entry.overrides, *study.overrides) if o.startswith("env.")]
                cfg, scenario = None, apply_overrides({"env": to_dict(load_scenario())}, env_overrides)["env"]
                scenario = from_dict(ScenarioConfig, scenario, "env")
                _check_controller(entry, scenario)
                scenario = to_dict(scenario)
            else:
                path = base / entry.config
                data = resolve(read_yaml(path), path.parent)
                # the study's overrides (and --quick's) come last, so they win over a trial's own
                data = apply_overrides(data, [*entry.overrides, *study.overrides, f"train.seed={seed}"])
                cfg = to_dict(from_mapping(data))  # validates now, not in a worker
                scenario = cfg["env"]
            results = (base / study.results_dir).resolve()
            specs.append(TrialSpec(
                name=entry.name, seed=seed,
                run_dir=str((base / study.runs_dir / f"{entry.name}-seed{seed}").resolve()),
                record_dir=str(results / "trials" / f"{entry.name}-seed{seed}"),
                policy_path=str(results / "policies" / f"{entry.name}_seed{seed}.pt"),
                config=cfg, controller=entry.controller, scenario=scenario,
                tracking_scenario=tracking,
                eval_episodes=study.eval_episodes, eval_seed=study.eval_seed,
            ))
    return specs
