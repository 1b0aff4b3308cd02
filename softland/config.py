"""Typed, validated configuration: frozen dataclasses loaded from YAML.

Every config section is a dataclass. :func:`from_dict` builds one from a plain
mapping, checking each value against the field's type annotation and rejecting
unknown keys; each dataclass's ``__post_init__`` checks the values' meaning
(``t_min <= t_max`` ...). Every error is a :class:`ConfigError` that names the
dotted key at fault, so ``lander.t_min: must be <= lander.t_max`` points at the
line to fix.
"""

from __future__ import annotations

import dataclasses
import math
import re
import types
import typing
from pathlib import Path
from typing import Any, Literal, TypeVar, Union

import yaml

T = TypeVar("T")


def _experiments_dir() -> Path:
    """The committed run configs, studies and scenarios: ``experiments/`` of a source tree, which an
    installed wheel carries as ``softland/configs`` (pyproject.toml maps the one onto the other)."""
    installed = Path(__file__).resolve().parent / "configs"
    return installed if installed.is_dir() else Path(__file__).resolve().parent.parent / "experiments"


EXPERIMENTS_DIR = _experiments_dir()


SHIPPED = {"run config": "", "study": "", "scenario": "scenarios", "campaign": "dispersions", "sweep": "sweeps"}  # kind -> folder of EXPERIMENTS_DIR
_MARK = {"run config": "algo:", "study": "trials:"}  # what a file of the kinds that share a folder holds


def shipped_names(kind: str) -> list[str]:
    """The names of the configs of ``kind`` that ship with softland (``sac-precision``, ``nominal``, ...)."""
    folder = EXPERIMENTS_DIR / SHIPPED[kind]
    return sorted(p.stem for p in folder.glob("*.yaml") if kind not in _MARK or _MARK[kind] in p.read_text(encoding="utf-8"))


def find_config(name: str | Path, kind: str, base_dir: Path | None = None) -> Path:
    """A config file by path (relative to ``base_dir`` if given, else to the working directory), or a
    shipped one by name, with or without ``.yaml`` and its folder (``sac-precision``, ``nominal``,
    ``scenarios/precision``): what a clone's ``experiments/`` and an installed wheel both hold."""
    path = Path(name).expanduser()
    given = path if path.is_absolute() or base_dir is None else base_dir / path
    tries = [given, given.with_name(given.name + ".yaml")]
    # Path() drops a leading ./, so the CLIs pass their config arguments on as strings
    explicit = path.is_absolute() or str(name).startswith(("./", "../"))
    if not explicit:
        for folder in (EXPERIMENTS_DIR / SHIPPED[kind], EXPERIMENTS_DIR):  # a shipped name, never a mistyped path's last part
            tries += [folder / path, folder / (str(path) + ".yaml")]
    for p in tries:
        if p.is_file():
            return p
    raise ConfigError("", f"no {kind} {str(name)!r}: not a file, nor one that ships with softland ({', '.join(shipped_names(kind))})")


def outputs_base(name: str | Path, found: Path) -> Path:
    """What the relative output paths (``runs_dir``, ``results_dir``, ``storage``) of the study or sweep
    ``found`` for the argument ``name`` are relative to: the file's folder; for a shipped file given by
    name, the folder it would have in a clone whose root is the working directory, so that it writes
    ``./runs`` and ``./results`` as a clone does, never into the installed package."""
    given = Path(name).expanduser()
    if given.is_file() or given.with_name(given.name + ".yaml").is_file():
        return found.resolve().parent
    return Path.cwd() / "experiments" / found.resolve().parent.relative_to(EXPERIMENTS_DIR.resolve())


class ConfigError(ValueError):
    """A configuration value is missing, unknown, mistyped or out of range.

    ``key`` is the dotted path of the offending key relative to the section
    that raised it; :func:`from_dict` prefixes the path of enclosing sections.
    """

    def __init__(self, key: str, message: str):
        self.key = key
        self.message = message
        super().__init__(f"{key}: {message}" if key else message)

    def __reduce__(self):  # copies and pickles (a worker's error reaching its driver) keep both parts
        return (type(self), (self.key, self.message))


def check(condition: bool, key: str, message: str) -> None:
    """Raise :class:`ConfigError` for ``key`` unless ``condition`` holds."""
    if not condition:
        raise ConfigError(key, message)


_PLAIN_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9._+-]*")


def check_plain_name(name: Any, key: str) -> None:
    """A name that becomes a file or directory name: letters, digits and ``._+-``, not starting
    with a dot, so it can never point outside the directory it is joined to (``../x``, ``/x``, ``a/b``)."""
    check(isinstance(name, str) and _PLAIN_NAME.fullmatch(name) is not None, key,
          f"must be a plain name (letters, digits, '.', '_', '+', '-'; not starting with '.'), got {name!r}")


def check_bounds(obj, **bounds: tuple[float, float]) -> None:
    """Each named field of ``obj`` (a number, or every number of a list) within [low, high].

    Every quantity has bounds so wide that no real configuration meets them, yet narrow
    enough that the float arithmetic of the simulator and the agents stays finite.
    """
    for key, (low, high) in bounds.items():
        value = getattr(obj, key)
        values = value if isinstance(value, (tuple, list)) else (value,)
        for v in values:
            if v is not None and not low <= v <= high:
                raise ConfigError(key, f"must be in [{low:g}, {high:g}], got {v!r}")


def _join(path: str, key: str) -> str:
    return f"{path}.{key}" if path and key else (path or key)


def _coerce(tp: Any, value: Any, path: str) -> Any:
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)
    if tp is Any:
        return value
    if origin in (Union, types.UnionType):
        return _coerce_union(args, value, path)
    if origin is Literal:
        if value not in args:
            raise ConfigError(path, f"must be one of {list(args)}, got {value!r}")
        return value
    if dataclasses.is_dataclass(tp):
        return from_dict(tp, value, path)
    if origin is tuple:
        return _coerce_tuple(args, value, path)
    if origin is dict:
        if not isinstance(value, dict):
            raise ConfigError(path, f"expected a mapping, got {type(value).__name__}")
        return {k: _coerce(args[1], v, _join(path, str(k))) for k, v in value.items()}
    if tp in _SCALARS:
        return _SCALARS[tp](value, path)
    raise TypeError(f"config type {tp!r} at {path} is not supported")


def _coerce_union(args: tuple, value: Any, path: str) -> Any:
    """The first member of the union that takes ``value``; else every member's complaint."""
    if value is None and type(None) in args:
        return None
    errors = []
    for arg in args:
        if arg is type(None):
            continue
        try:
            return _coerce(arg, value, path)
        except ConfigError as e:
            errors.append(e.message)
    raise ConfigError(path, " or ".join(errors))


def _coerce_tuple(args: tuple, value: Any, path: str) -> tuple:
    """A list as ``tuple[X, ...]`` (any length) or ``tuple[X, Y, ...]`` (exactly that many)."""
    if not isinstance(value, (list, tuple)):
        raise ConfigError(path, f"expected a list, got {type(value).__name__} {value!r}")
    if len(args) == 2 and args[1] is Ellipsis:
        return tuple(_coerce(args[0], v, f"{path}[{i}]") for i, v in enumerate(value))
    if len(value) != len(args):
        raise ConfigError(path, f"expected a list of {len(args)} values, got {len(value)}")
    return tuple(_coerce(a, v, f"{path}[{i}]") for i, (a, v) in enumerate(zip(args, value)))


def _coerce_bool(value: Any, path: str) -> bool:
    if not isinstance(value, bool):
        raise ConfigError(path, f"expected true/false, got {value!r}")
    return value


def _coerce_int(value: Any, path: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        if isinstance(value, float) and value.is_integer():
            return int(value)
        raise ConfigError(path, f"expected an integer, got {value!r}")
    return value


def _coerce_float(value: Any, path: str) -> float:
    if isinstance(value, str):  # YAML 1.1 reads 3e-4 (no dot) as a string
        try:
            value = float(value)
        except ValueError:
            raise ConfigError(path, f"expected a number, got {value!r}") from None
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(path, f"expected a number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise ConfigError(path, f"must be a finite number, got {value}")
    return value


def _coerce_str(value: Any, path: str) -> str:
    if not isinstance(value, str):
        raise ConfigError(path, f"expected a string, got {value!r}")
    return value


_SCALARS = {bool: _coerce_bool, int: _coerce_int, float: _coerce_float, str: _coerce_str}


def from_dict(cls: type[T], data: Any, path: str = "") -> T:
    """Build dataclass ``cls`` from mapping ``data``; unknown keys and bad types raise."""
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ConfigError(path, f"expected a mapping, got {type(data).__name__} {data!r}")
    hints = typing.get_type_hints(cls)
    known = [f.name for f in dataclasses.fields(cls) if f.init]
    unknown = [k for k in data if k not in known]
    if unknown:
        raise ConfigError(_join(path, str(unknown[0])), f"unknown key (known keys: {', '.join(known)})")
    kwargs = {k: _coerce(hints[k], v, _join(path, k)) for k, v in data.items()}
    try:
        return cls(**kwargs)
    except ConfigError as e:
        raise ConfigError(_join(path, e.key), e.message) from None
    except TypeError as e:  # a required field is missing
        raise ConfigError(path, str(e)) from None


def to_dict(obj: Any) -> Any:
    """Plain-data (YAML-safe) form of a config dataclass."""
    if dataclasses.is_dataclass(obj):
        return {f.name: to_dict(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, (list, tuple)):
        return [to_dict(v) for v in obj]
    if isinstance(obj, dict):
        return {k: to_dict(v) for k, v in obj.items()}
    return obj


class _StrictLoader(yaml.SafeLoader):
    """YAML as plain data, with three traps of YAML 1.1 closed:

    - aliases are refused: a few hundred bytes of nested aliases expand to gigabytes (the
      "billion laughs"), and no softland config needs one;
    - a key given twice is refused instead of the last one silently winning;
    - only ``true`` and ``false`` are booleans (YAML 1.2), so ``mode: off`` stays the string "off".
    """

    def compose_node(self, parent, index):
        if self.check_event(yaml.AliasEvent):
            event = self.peek_event()
            raise yaml.constructor.ConstructorError(None, None, f"aliases (*{event.anchor}) are not accepted in softland configs", event.start_mark)
        return super().compose_node(parent, index)

    def construct_mapping(self, node, deep=False):
        seen = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=True)
            if not isinstance(key, (str, int, float, bool, type(None))):
                raise yaml.constructor.ConstructorError(None, None, f"a key must be a plain value, got {type(key).__name__}", key_node.start_mark)
            if key in seen:
                raise yaml.constructor.ConstructorError(None, None, f"key {key!r} is given twice", key_node.start_mark)
            seen.add(key)
        return super().construct_mapping(node, deep)


_BOOL = "tag:yaml.org,2002:bool"
_StrictLoader.yaml_implicit_resolvers = {c: [r for r in rs if r[0] != _BOOL] for c, rs in yaml.SafeLoader.yaml_implicit_resolvers.items()}
_StrictLoader.add_implicit_resolver(_BOOL, re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$"), list("tTfF"))


def load_yaml(text: str):
    """Parse YAML text as plain data (see :class:`_StrictLoader`); raises yaml.YAMLError."""
    return yaml.load(text, Loader=_StrictLoader)  # noqa: S506 - a SafeLoader subclass


def read_yaml(path: str | Path) -> dict:
    """Read a YAML mapping; a missing file or malformed YAML raises ConfigError naming the file."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as e:
        raise ConfigError("", f"cannot read config file {path}: {e.strerror}") from None
    except UnicodeDecodeError as e:
        raise ConfigError("", f"config file {path} is not UTF-8 text (byte {e.start}: {e.reason}); is it a YAML file?") from None
    try:
        data = load_yaml(text)
    except yaml.YAMLError as e:
        raise ConfigError("", f"malformed YAML in {path}: {' '.join(str(e).split())}") from None
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ConfigError("", f"{path} must hold a mapping at the top level, got {type(data).__name__}")
    return data


def apply_overrides(data: dict, overrides: list[str]) -> dict:
    """Apply ``key=value`` strings (dotted keys, YAML-typed values) to a nested mapping.

    Unknown keys are not detected here but by :func:`from_dict`, which sees the result.
    """
    data = _deep_copy(data)
    for item in overrides:
        if "=" not in item:
            raise ConfigError(item, "override must look like key=value")
        key, raw = item.split("=", 1)
        key = key.strip()
        try:
            value = load_yaml(raw)
        except yaml.YAMLError as e:
            raise ConfigError(key, f"cannot parse value {raw!r}: {' '.join(str(e).split())}") from None
        node = data
        parts = key.split(".")
        for i, part in enumerate(parts[:-1]):
            child = node.get(part)
            if child is None:
                child = node[part] = {}
            if not isinstance(child, dict):
                raise ConfigError(".".join(parts[: i + 1]), "is not a section; cannot set a key below it")
            node = child
        if isinstance(node.get(parts[-1]), dict) and not isinstance(value, dict) and not (value is None and raw.strip()):
            # an explicit null may drop a section (--env sets env=null); an empty or scalar value is a slip
            raise ConfigError(key, f"is a section; set a key below it (e.g. {key}.NAME=VALUE), not {raw!r}")
        node[parts[-1]] = value
    return data


def _deep_copy(data: Any) -> Any:
    if isinstance(data, dict):
        return {k: _deep_copy(v) for k, v in data.items()}
    if isinstance(data, list):
        return [_deep_copy(v) for v in data]
    return data
