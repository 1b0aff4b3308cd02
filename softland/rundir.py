"""One live owner per run directory: an OS file lock that dies with its process.

A process that trains into a run directory (or runs a study's trial in it) holds an
exclusive ``flock`` on ``DIR/.lock``; a second process is refused at once, with the
owner's pid. The kernel drops the lock when the owner exits, kill -9 included, so no
stale lock is ever left. Within one process the lock is re-entrant: a study's trial holds
it while its :class:`~softland.trainer.Trainer` takes it again.
"""

from __future__ import annotations

import fcntl
import os
from pathlib import Path

# This process's locks, directory -> [file descriptor, holders]: the kernel's flock is per
# open file, so a second open() in the same process would be refused by its own first one.
_HELD: dict[str, list[int]] = {}


class DirectoryBusy(RuntimeError):
    """Another live process owns the directory."""


class DirectoryLock:
    """``with DirectoryLock(run_dir):`` or ``acquire()`` / ``release()``; acquiring twice is a no-op."""

    def __init__(self, directory: str | Path, what: str = "run directory"):
        self.directory, self.what, self.held = Path(directory), what, False

    def acquire(self) -> DirectoryLock:
        if self.held:
            return self
        key = str(self.directory.resolve())
        if key in _HELD:
            _HELD[key][1] += 1
        else:
            self.directory.mkdir(parents=True, exist_ok=True)
            fd = os.open(self.directory / ".lock", os.O_RDWR | os.O_CREAT, 0o644)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                owner = os.pread(fd, 32, 0).decode(errors="replace").strip() or "unknown"
                os.close(fd)
                raise DirectoryBusy(f"{self.what} {self.directory} is in use by another process (pid {owner})") from None
            os.ftruncate(fd, 0)
            os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
            _HELD[key] = [fd, 1]
        self.held = True
        return self

    def release(self) -> None:
        if not self.held:
            return
        key = str(self.directory.resolve())
        entry = _HELD[key]
        entry[1] -= 1
        if entry[1] == 0:
            os.close(entry[0])  # closing the file drops the flock
            del _HELD[key]
        self.held = False

    def __enter__(self) -> DirectoryLock:
        return self.acquire()

    def __exit__(self, *exc) -> None:
        self.release()


# What a training run, a study's trial and a sweep's seed write in their run directory (the
# trainer, its hooks, softland.sweep's validation), and so the only names softland ever removes
# there: a user's own files in a directory they point a run at are never touched.
# tests/test_safety.py trains into a directory and checks that it holds nothing else.
RUN_DIR_FILES = frozenset({
    ".lock", ".worker_pid", "checkpoint.pt", "policy.pt", "policy_last.pt", "policy_best.pt", "episodes.csv", "evals.csv",
    "summary.json", "config.yaml", "progress.json", "resume.log", "init_from.json", "validation.json", "selection.csv",
})
RUN_DIR_FOLDERS = frozenset({"tb", "candidates"})


def written_by_a_run(path: Path) -> bool:
    """Whether ``path`` (an entry of a run directory) is one softland's runs write: a run file, a run
    folder, or the temporary of an atomic write of a run file (``NAME.*.tmp``)."""
    name = path.name
    if name.endswith(".tmp"):
        return path.is_file() and not path.is_symlink() and any(name.startswith(f + ".") for f in RUN_DIR_FILES)
    return (name in RUN_DIR_FILES and not path.is_dir()) or (name in RUN_DIR_FOLDERS and path.is_dir() and not path.is_symlink())


def clear_run_files(directory: Path, keep: tuple[str, ...] = (".lock",)) -> list[Path]:
    """Remove what an earlier run left in ``directory`` (see :data:`RUN_DIR_FILES`) and nothing else;
    return what was left because softland did not write it."""
    import shutil

    foreign = []
    for p in Path(directory).iterdir():
        if p.name in keep:
            continue
        if not written_by_a_run(p):
            foreign.append(p)
        elif p.is_dir() and not p.is_symlink():
            shutil.rmtree(p)
        else:
            p.unlink()
    return foreign
