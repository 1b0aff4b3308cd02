"""Worker processes that end with the process that started them.

A spawned worker of a ``ProcessPoolExecutor`` (a study's trial, a plan solver) blocks on its
queue and lives on when its parent is killed (``kill``, an out-of-memory kill): an orphan that
trains or solves for nobody, on a core somebody else needs. :func:`end_with_parent`, the pools'
initializer, watches the parent and exits with it.
"""

from __future__ import annotations

import multiprocessing
import os
import threading


def end_with_parent() -> None:
    """In a worker process: exit as soon as the parent process has gone."""
    parent = multiprocessing.parent_process()
    if parent is None:
        return

    def watch() -> None:
        parent.join()  # returns when the parent's end of the sentinel pipe closes: the parent is gone
        os._exit(1)

    threading.Thread(target=watch, name="end-with-parent", daemon=True).start()
