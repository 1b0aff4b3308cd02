"""A finished trial's record: what it leaves under ``results_dir/trials/NAME-seedK/``
(``result.json``, ``episodes.csv``, ``eval_trajectories.npz``) and its policy under
``results_dir/policies/``.

Records are small and committed, so a fresh clone rebuilds the report and skips finished trials
without the run directories. ``result.json`` is a :class:`softland.checkpoint.KeyedRecords`
record: beside the result it keeps what the trial was made from (its config, scenario,
controller with its gains and version, and Table 5 landers) and its policy's SHA-256. A record made from other inputs than
the study's now, or beside another policy, is an error (:class:`StaleRecordError`), never
silently reused.
"""

from __future__ import annotations

import dataclasses
import hashlib
import shutil
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from softland.checkpoint import KeyedRecords, sha256_of, write_bytes_atomic
from softland.config import ConfigError, from_dict, to_dict
from softland.study.config import TrialSpec


@dataclass(frozen=True)
class TrainInfo:
    env_steps: int
    episodes: int | None
    wall_s: float
    recovered: str | None = None  # records rebuilt from an older report say what was lost


@dataclass(frozen=True)
class TrialResult:
    """A finished trial: ``result.json`` of its record."""

    name: str
    seed: int
    table5: dict  # :func:`softland.evaluate.summarize_landings` of its Table 5 landings
    eval_wall_s: float
    config: dict | None
    scenario: dict
    train: TrainInfo | None = None

    @property
    def algo(self) -> str | None:
        return self.config["algo"] if self.config else None

    @classmethod
    def from_json(cls, data: dict) -> TrialResult:
        train = data.get("train")
        return cls(**{**data, "train": TrainInfo(**train) if train else None})


@dataclass(frozen=True)
class TrialOutput:
    """Everything a finished trial leaves in ``results/``, as data: what a remote worker sends back."""

    result: TrialResult
    arrays: dict  # eval_trajectories.npz
    episodes_csv: bytes | None  # the training log; None for a controller
    policy: bytes | None  # the policy file


RECORD_VERSION = 1  # of the trial records (result.json): bump when what a record holds changes


def record_inputs(spec: TrialSpec) -> dict:
    """What a trial's record answers for: a record of other inputs is never used."""
    from softland.evaluate import controller_gains

    return {"config": spec.config, "scenario": spec.scenario, "controller": spec.controller,
            "gains": None if spec.controller is None else controller_gains(spec.controller),
            "eval_episodes": spec.eval_episodes, "eval_seed": spec.eval_seed}


def _record_changes(stored, wanted) -> list[str]:
    if not isinstance(stored, dict):
        return ["no inputs"]
    return (config_changes(_with_defaults(stored.get("config"), "config"), wanted["config"])
            + config_changes(_with_defaults(stored.get("scenario"), "scenario"), wanted["scenario"])
            + [f"{k}: {stored.get(k)!r} -> {wanted[k]!r}" for k in ("controller", "gains", "eval_episodes", "eval_seed")
               if stored.get(k) != wanted[k]])


def _with_defaults(recorded, kind: str):
    """A recorded run config or scenario with every key added since filled in with its default,
    so that a study setting a new key to anything but its default no longer matches the record.
    A record holding a key the schema no longer has is compared on the keys both hold."""
    from softland.runconfig import from_mapping
    from softland.scenario import ScenarioConfig

    if not isinstance(recorded, dict):
        return recorded
    try:
        return to_dict(from_mapping(recorded)) if kind == "config" else to_dict(from_dict(ScenarioConfig, recorded, "env"))
    except (ConfigError, TypeError, ValueError):
        return recorded


def _records(record_dir: str | Path) -> KeyedRecords:
    return KeyedRecords(record_dir, "trial", RECORD_VERSION, _record_changes)


def write_record(spec: TrialSpec, output: TrialOutput) -> None:
    """Write a finished trial's record (its result, landings and training log) and its policy."""
    record = Path(spec.record_dir)
    tmp = record.with_name(record.name + ".tmp")
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    np.savez_compressed(tmp / "eval_trajectories.npz", **output.arrays)
    if output.episodes_csv is not None:
        (tmp / "episodes.csv").write_bytes(output.episodes_csv)
    if output.policy is not None:
        Path(spec.policy_path).parent.mkdir(parents=True, exist_ok=True)
        write_bytes_atomic(Path(spec.policy_path), [output.policy])
    result = {k: v for k, v in dataclasses.asdict(output.result).items() if k not in ("config", "scenario")}
    result["policy_sha256"] = hashlib.sha256(output.policy).hexdigest() if output.policy is not None else None
    _records(tmp).write(record_inputs(spec), result, name="result")  # last: a record with result.json is complete
    shutil.rmtree(record, ignore_errors=True)
    tmp.replace(record)


class StaleRecordError(ValueError):
    """A committed record was made from other inputs than the study asks for now."""


def _flat(d, prefix: str = "") -> dict:
    if not isinstance(d, dict):
        return {prefix: d}
    out = {}
    for k, v in d.items():
        out.update(_flat(v, f"{prefix}.{k}" if prefix else str(k)))
    return out


def config_changes(recorded, wanted) -> list[str]:
    """``key: recorded -> wanted`` for every key both configs hold with different values.

    A key only one side holds is an option added after the record, whose default keeps
    the behaviour the record was made with, so it is not a change.
    """
    a, b = _flat(recorded), _flat(wanted)
    norm = lambda v: list(v) if isinstance(v, tuple) else v  # noqa: E731  (YAML/JSON lists vs tuples)
    return [f"{k}: {a[k]!r} -> {b[k]!r}" for k in sorted(a.keys() & b.keys()) if norm(a[k]) != norm(b[k])]


def _implausible_record(spec: TrialSpec, result) -> str | None:
    """What makes ``result`` no record of ``spec``'s landings, or None (a result of another shape
    is refused by :meth:`KeyedRecords.read`, which runs this check)."""
    if (result["name"], result["seed"]) != (spec.name, spec.seed):
        return f"the record of {result['name']} seed {result['seed']}"
    table5 = result["table5"]
    if table5["episodes"] != spec.eval_episodes or sum(table5["outcomes"].values()) != spec.eval_episodes:
        return f"{table5['episodes']} landings, {sum(table5['outcomes'].values())} outcomes, for {spec.eval_episodes} Table 5 landers"
    if abs(table5["success_rate"] - table5["outcomes"]["landed"] / spec.eval_episodes) > 1e-9:
        return f"a success rate of {table5['success_rate']} for {table5['outcomes']['landed']} landed"
    recorded = result["policy_sha256"]
    if spec.config is not None:
        policy = Path(spec.policy_path)
        if not policy.is_file():
            return f"its policy {policy} is missing"
        if sha256_of(policy) != recorded:
            return f"{policy} is not the policy it was made with (SHA-256 differs)"
    return None


def load_record(spec: TrialSpec) -> TrialResult:
    """A trial's recorded result, checked against the spec it should answer."""
    record = Path(spec.record_dir)
    result, problem = _records(record).read(record_inputs(spec), lambda r: _implausible_record(spec, r), name="result")
    if problem:
        raise StaleRecordError(
            f"record {record} of trial {spec.name} seed {spec.seed} is {problem}; delete it (and its run directory "
            f"{spec.run_dir}) to rerun the trial"
        )
    fields = {k: v for k, v in result.items() if k != "policy_sha256"}
    try:
        return TrialResult.from_json({**fields, "config": spec.config, "scenario": spec.scenario})
    except TypeError as e:  # fields this softland does not know, or lacks
        raise StaleRecordError(f"record {record} of trial {spec.name} seed {spec.seed} is not a trial record this softland reads ({e}); "
                               f"delete it (and its run directory {spec.run_dir}) to rerun the trial") from None


def finished_results(specs: list[TrialSpec]) -> tuple[list[TrialResult], list[TrialSpec]]:
    """(results of finished trials, specs not finished), in plan order."""
    done, missing = [], []
    for s in specs:
        if (Path(s.record_dir) / "result.json").exists():
            done.append(load_record(s))
        else:
            missing.append(s)
    return done, missing
