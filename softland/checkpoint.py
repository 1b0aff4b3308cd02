"""Run files (checkpoints, policies, JSON): written atomically, read as data, never as code.

A softland file is one header line and a payload::

    softland-file\n
    {"format":"softland-policy","version":2,"bytes":N,"sha256":"..."}\n
    <N bytes: torch.save of plain data and tensors>

Loading checks the header, the payload's size and SHA-256, and only then unpickles it
with ``torch.load(weights_only=True)``, which builds tensors and plain Python data and
refuses every other object: a shared policy or checkpoint cannot run code, and a flipped
byte is reported as corruption instead of giving other actions. NumPy arrays (random
generator states, env states, replay buffers) travel as tensors (:func:`encode`).
"""

from __future__ import annotations

import hashlib
import io
import json
import os
from pathlib import Path

import numpy as np

MAGIC = b"softland-file\n"
VERSION = 2
_HEADER_KEYS = {"format", "version", "bytes", "sha256"}
_NDARRAY = "__ndarray__"


class CheckpointError(ValueError):
    """A checkpoint or policy file cannot be used; the message says why and names the file."""


class WriteError(OSError):
    """A run file could not be written; the message names the file and the system's reason."""


def encode(obj):
    """``obj`` with every NumPy array as a tensor (marked, so :func:`decode` restores it) and
    every NumPy scalar as a Python number: what ``torch.load(weights_only=True)`` accepts."""
    import torch

    if isinstance(obj, np.ndarray):
        return {_NDARRAY: torch.from_numpy(np.ascontiguousarray(obj))}
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, dict):
        return {k: encode(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return type(obj)(encode(v) for v in obj)
    return obj


def decode(obj):
    """Inverse of :func:`encode`."""
    if isinstance(obj, dict):
        if len(obj) == 1 and _NDARRAY in obj:
            return obj[_NDARRAY].numpy()
        return {k: decode(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return type(obj)(decode(v) for v in obj)
    return obj


def write_bytes_atomic(path: Path, chunks: list[bytes]) -> None:
    """Write to a temporary file next to ``path``, fsync, then rename over it; on failure the
    temporary file is removed and ``path`` keeps what it held."""
    tmp = path.with_name(f"{path.name}.{os.getpid()}.tmp")  # one per process: two writers never share a temporary
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with open(tmp, "wb") as f:
            for chunk in chunks:
                f.write(chunk)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except OSError as e:
        try:
            tmp.unlink()
        except OSError:
            pass
        raise WriteError(f"cannot write {path}: {e.strerror or e}") from None


def save_file(path: str | Path, kind: str, payload: dict) -> None:
    """Write ``payload`` (plain data, tensors, NumPy arrays) as a softland file of ``kind``."""
    import torch

    buf = io.BytesIO()
    torch.save(encode(payload), buf)
    data = buf.getvalue()
    header = {"format": kind, "version": VERSION, "bytes": len(data), "sha256": hashlib.sha256(data).hexdigest()}
    line = json.dumps(header, separators=(",", ":"), sort_keys=True).encode() + b"\n"
    write_bytes_atomic(Path(path), [MAGIC, line, data])


def load_file(path: str | Path, kind: str) -> dict:
    """The payload of a file written by :func:`save_file` as ``kind``, checked before it is read."""
    import torch

    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"{kind} file {path} does not exist")
    try:
        raw = path.read_bytes()
    except OSError as e:
        raise CheckpointError(f"cannot read {kind} file {path}: {e.strerror}") from None
    if not raw.startswith(MAGIC):
        raise CheckpointError(
            f"{path} is not a softland {kind} file (no softland header; softland never unpickles foreign or pre-0.2 files)"
        )
    end = raw.find(b"\n", len(MAGIC))
    try:
        header = json.loads(raw[len(MAGIC) : end].decode("ascii")) if end > 0 else None
    except (UnicodeDecodeError, ValueError):
        header = None
    if not isinstance(header, dict) or set(header) != _HEADER_KEYS:
        raise CheckpointError(f"{path} is corrupt (unreadable softland header)")
    if header["format"] != kind:
        raise CheckpointError(f"{path} is a {header['format']!r} file, not a softland {kind} file")
    if header["version"] != VERSION:
        raise CheckpointError(f"{path} has format version {header['version']!r}; this softland reads version {VERSION}")
    data = raw[end + 1 :]
    if len(data) != header["bytes"]:
        raise CheckpointError(f"{path} is truncated or corrupt ({len(data)} payload bytes, the header says {header['bytes']})")
    if hashlib.sha256(data).hexdigest() != header["sha256"]:
        raise CheckpointError(f"{path} is corrupt (its payload does not match the SHA-256 in its header)")
    try:
        obj = torch.load(io.BytesIO(data), map_location="cpu", weights_only=True)
    except Exception as e:  # noqa: BLE001 - weights_only refuses with several exception types
        first = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
        raise CheckpointError(f"{path} holds something other than tensors and plain data; refusing to load it ({first})") from None
    if not isinstance(obj, dict):
        raise CheckpointError(f"{path} is not a softland {kind} file")
    try:
        return decode(obj)
    except (AttributeError, TypeError) as e:
        raise CheckpointError(f"{path} is not a softland {kind} file ({e})") from None


def write_json(path: str | Path, obj) -> None:
    """Write ``obj`` as indented JSON through a temporary file, so a reader never sees half a file."""
    write_bytes_atomic(Path(path), [(json.dumps(obj, indent=2) + "\n").encode()])
