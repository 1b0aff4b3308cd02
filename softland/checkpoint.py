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
import secrets
import warnings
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
    tmp = None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        # a new file of a fresh name (O_EXCL): two writers never share a temporary, and a link planted
        # at a temporary's name is never followed
        name = path.with_name(f"{path.name}.{os.getpid()}.{secrets.token_hex(4)}.tmp")
        fd = os.open(name, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW, 0o644)
        tmp = name
        with os.fdopen(fd, "wb") as f:
            for chunk in chunks:
                f.write(chunk)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except OSError as e:
        if tmp is not None:
            tmp.unlink(missing_ok=True)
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


_HEADER_MAX = 4096  # bytes: a softland header is about 150


def load_file(path: str | Path, kind: str) -> dict:
    """The payload of a file written by :func:`save_file` as ``kind``, checked before it is read."""
    import torch

    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"{kind} file {path} does not exist")
    try:
        with open(path, "rb") as f:  # the header first: a foreign or oversized file is refused unread
            head = f.read(len(MAGIC) + _HEADER_MAX)
            if not head.startswith(MAGIC):
                raise CheckpointError(
                    f"{path} is not a softland {kind} file (no softland header; softland never unpickles foreign or pre-0.2 files)"
                )
            end = head.find(b"\n", len(MAGIC))
            try:
                header = json.loads(head[len(MAGIC) : end].decode("ascii")) if end > 0 else None
            except (UnicodeDecodeError, ValueError):
                header = None
            if not isinstance(header, dict) or set(header) != _HEADER_KEYS or not isinstance(header["bytes"], int):
                raise CheckpointError(f"{path} is corrupt (unreadable softland header)")
            if header["format"] != kind:
                raise CheckpointError(f"{path} is a {header['format']!r} file, not a softland {kind} file")
            if header["version"] != VERSION:
                raise CheckpointError(f"{path} has format version {header['version']!r}; this softland reads version {VERSION}")
            size = os.fstat(f.fileno()).st_size - (end + 1)
            if size != header["bytes"]:
                raise CheckpointError(f"{path} is truncated or corrupt ({size} payload bytes, the header says {header['bytes']})")
            f.seek(end + 1)
            data = f.read()
    except OSError as e:
        raise CheckpointError(f"cannot read {kind} file {path}: {e.strerror}") from None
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


def as_data(obj):
    """``obj`` as JSON would give it back (tuples as lists, keys as strings): how inputs are compared."""
    return json.loads(json.dumps(obj, sort_keys=True))


def sha256_of(path: str | Path) -> str:
    """The SHA-256 of a file's bytes, read in chunks."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


class KeyedRecords:
    """A cache of results as JSON files, each kept beside the inputs it was made from.

    The file name is a digest of (``kind``, ``version``, inputs), or a name the caller gives; a
    reader compares the stored inputs with its own before using the result and checks that the
    result is plausible, so a record of other inputs, a record whose name was copied, or a
    damaged one is never used. :meth:`load` then computes it again; :meth:`read` says why, for a
    caller that must refuse instead (a study's records cost hours to remake). A record that
    cannot be written costs nothing but a warning.
    ``version``: bump it when what the result means changes (older records are then not used).
    ``differences(stored, wanted)``: how inputs are compared, as a list of what differs
    (default: any difference of the inputs as data).
    """

    def __init__(self, directory: str | Path, kind: str, version: int, differences=None):
        self.directory, self.kind, self.version = Path(directory), kind, version
        self.differences = differences or (lambda stored, wanted: [] if stored == wanted else ["other inputs"])

    def path(self, inputs, name: str | None = None) -> Path:
        """``NAME.json`` where the caller names its records (one per name: a record of other inputs is
        replaced), else a digest of the inputs."""
        if name is None:
            name = hashlib.sha256(json.dumps([self.kind, self.version, as_data(inputs)], sort_keys=True).encode()).hexdigest()[:24]
        return self.directory / f"{name}.json"

    def read(self, inputs, check=None, name: str | None = None):
        """``(result, None)`` for a record that answers ``inputs``, ``(None, None)`` where there is none
        yet, and ``(None, why)`` for one that is unreadable, of other inputs or implausible.
        ``check(result)`` returns what is implausible about a result (None: nothing)."""
        path = self.path(inputs, name)
        try:
            stored = json.loads(path.read_text(encoding="utf-8"))
        except (FileNotFoundError, NotADirectoryError):  # none yet (or no cache directory can exist there)
            return None, None
        except (OSError, ValueError) as e:
            return None, f"unreadable ({e})"
        if not isinstance(stored, dict) or (stored.get("kind"), stored.get("version")) != (self.kind, self.version):
            return None, f"not a {self.kind} record of version {self.version}"
        if "result" not in stored:
            return None, "a record without a result"
        changes = self.differences(stored.get("inputs"), as_data(inputs))
        if changes:
            return None, f"made from other inputs ({'; '.join(changes[:5])}{'; ...' if len(changes) > 5 else ''})"
        try:
            problem = check(stored["result"]) if check is not None else None
        except (KeyError, TypeError, AttributeError, ValueError, IndexError) as e:  # a result not of the shape the check reads
            problem = f"not of this record's shape ({e!r})"
        if problem:
            return None, f"implausible: {problem}"
        return stored["result"], None

    def load(self, inputs, check=None, name: str | None = None):
        """The stored result for ``inputs``, or None (none yet, or one that does not answer them:
        it is then computed again, with a warning)."""
        result, problem = self.read(inputs, check, name)
        if problem:
            warnings.warn(f"softland: ignoring {self.path(inputs, name)}: {problem}; computing it again", stacklevel=2)
        return result

    def write(self, inputs, result, name: str | None = None) -> None:
        """Keep ``result`` for ``inputs``, raising :class:`OSError` where it cannot be written."""
        write_json(self.path(inputs, name), {"kind": self.kind, "version": self.version, "inputs": as_data(inputs), "result": result})

    def save(self, inputs, result, name: str | None = None) -> bool:
        """Keep ``result`` for ``inputs``; False (and a warning) where it cannot be written."""
        try:
            self.write(inputs, result, name)
        except OSError as e:
            warnings.warn(f"softland: could not keep the {self.kind} record ({e}); the result is used, not cached", stacklevel=2)
            return False
        return True


def check_output_path(path: str | Path, what: str, inputs: tuple = (), directory: bool = False) -> None:
    """Refuse, before any work, an output that could not be written or that would overwrite one of
    ``inputs``: its nearest existing parent must be a writable directory (a ``directory`` output
    may exist already, as a directory)."""
    path = Path(path)
    if any(Path(i).resolve() == path.resolve() for i in inputs if i is not None):
        raise ValueError(f"{what} {path} is also an input: it would be overwritten; write it elsewhere")
    if path.exists() and path.is_dir() != directory:
        raise ValueError(f"{what} {path} is {'not ' if directory else ''}a directory")
    parent = path if directory and path.exists() else path.parent
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir() or not os.access(parent, os.W_OK | os.X_OK):
        raise ValueError(f"{what} {path} cannot be written: {parent} is not a writable directory")
