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
