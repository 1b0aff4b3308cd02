"""Atomic run files (checkpoints, policies, JSON) with clear errors for missing, truncated or foreign files."""

from __future__ import annotations

import json
import os
import pickle
import zipfile
from pathlib import Path


class CheckpointError(ValueError):
    """A checkpoint or policy file cannot be used; the message says why and names the file."""


def save_atomic(obj, path: str | Path) -> None:
    """Write to a temporary file next to ``path``, fsync, then rename over it."""
    import torch  # here, so that writing JSON does not import torch

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "wb") as f:
        torch.save(obj, f)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def write_json(path: str | Path, obj) -> None:
    """Write ``obj`` as indented JSON through a temporary file, so a reader never sees half a file."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(obj, indent=2) + "\n")
    os.replace(tmp, path)


def load_file(path: str | Path, kind: str) -> dict:
    """Load a file written by :func:`save_atomic` whose ``format`` entry is ``kind``."""
    import torch

    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"{kind} file {path} does not exist")
    try:
        obj = torch.load(path, map_location="cpu", weights_only=False)
    except (EOFError, RuntimeError, pickle.UnpicklingError, zipfile.BadZipFile, OSError) as e:
        raise CheckpointError(f"{kind} file {path} is truncated or corrupt ({type(e).__name__}: {e})") from None
    if not isinstance(obj, dict) or obj.get("format") != kind:
        raise CheckpointError(f"{path} is not a softland {kind} file")
    return obj
