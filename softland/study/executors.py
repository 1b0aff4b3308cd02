"""The executors: a study's trials run many at once, with one progress bar for all. Locally
in spawned worker processes (one torch thread each, ending with the driver), or as Ray tasks on
a cluster (the ``ray`` extra; docs/scale-out.md), retried when their worker dies, the driver
writing every record as it comes back.

What a worker runs (:func:`softland.study.trial.run_trial`, :func:`ray_trial`) is a
module-level function, so that a spawned process or a Ray worker imports it by name.
"""

from __future__ import annotations

import concurrent.futures as cf
import json
import multiprocessing
import shutil
from dataclasses import replace
from pathlib import Path

from softland.rundir import DirectoryBusy, DirectoryLock
from softland.study.config import StudyConfig, TrialSpec
from softland.study.records import TrialOutput, TrialResult, write_record
from softland.study.trial import Skipped, run_trial, train_and_evaluate
from softland.workers import end_with_parent


def _progress(specs: list[TrialSpec]) -> tuple[int, int]:
    done = total = 0
    for s in specs:
        steps = s.total_steps
        total += steps
        p = Path(s.run_dir)
        if (Path(s.record_dir) / "result.json").exists():
            done += steps
        elif (p / "progress.json").exists():
            try:
                done += json.loads((p / "progress.json").read_text())["step"]
            except (ValueError, KeyError):
                pass
    return done, total


def run_study(study: StudyConfig, specs: list[TrialSpec], workers: int | None = None, progress: bool = True) -> list[TrialResult]:
    """Run ``specs`` (skipping finished ones) in worker processes, with one progress bar for all."""
    from tqdm import tqdm

    workers = workers or study.workers
    results: list[TrialResult] = []
    done0, total = _progress(specs)
    bar = tqdm(total=max(total, 1), initial=done0, unit="step", disable=not progress, dynamic_ncols=True, desc=study.name)
    ctx = multiprocessing.get_context("spawn")
    with cf.ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=end_with_parent) as pool:  # no orphan trains on
        futures = {pool.submit(run_trial, s): s for s in specs}
        pending = set(futures)
        while pending:
            finished, pending = cf.wait(pending, timeout=2.0)
            for f in finished:
                result = f.result()  # a failed trial raises here, with its own message
                if isinstance(result, Skipped):
                    bar.write(f"skipped {result.name} seed {result.seed}: {result.why}")
                else:
                    results.append(result)
            # the pool marks a queued call running one ahead of a free worker
            running = min(workers, sum(1 for f in pending if f.running()))
            done, _ = _progress(specs)
            bar.n = min(done, total)
            bar.set_postfix_str(f"trials done {len(results)}/{len(specs)}, running {running}, left {len(pending) - running}")
            bar.refresh()
    bar.close()
    return results


RAY_RETRIES = 3  # a trial whose worker dies is run again this many times


def ray_trial(spec: TrialSpec, storage: str | None) -> TrialOutput | Skipped:
    """One trial as a Ray task. With ``storage`` (a directory every worker sees) it trains in
    ``storage/NAME-seedK`` and a retry resumes from the last checkpoint; without, in a fresh
    local directory, so a retry starts over. The record comes back as data."""
    import os
    import tempfile

    run_dir = Path(storage) / Path(spec.run_dir).name if storage else Path(tempfile.mkdtemp(prefix=f"softland-{spec.name}-seed{spec.seed}-"))
    run_dir.mkdir(parents=True, exist_ok=True)
    (run_dir / ".worker_pid").write_text(str(os.getpid()))  # who trains here (docs/scale-out.md; the kill test reads it)
    try:
        lock = DirectoryLock(run_dir, "trial").acquire()
    except DirectoryBusy as e:
        return Skipped(spec.name, spec.seed, str(e))
    try:
        return train_and_evaluate(spec, run_dir)
    finally:
        lock.release()
        if not storage:
            shutil.rmtree(run_dir, ignore_errors=True)


def run_study_ray(study: StudyConfig, specs: list[TrialSpec], address: str | None = None, storage: Path | None = None,
                  workers: int | None = None, progress: bool = True) -> list[TrialResult]:
    """Run ``specs`` as Ray tasks (one CPU each, retried if their worker dies); the driver writes
    every record and policy as it comes back."""
    import ray
    from tqdm import tqdm

    if not ray.is_initialized():
        ray.init(address=address, num_cpus=None if address else (workers or study.workers), include_dashboard=False,
                 log_to_driver=False, configure_logging=False)
    remote = ray.remote(num_cpus=1, max_retries=RAY_RETRIES, retry_exceptions=False)(ray_trial)
    store = str(storage.resolve()) if storage else None
    specs_seen = specs
    if store:  # the driver's progress reads the run directories on the shared storage
        specs_seen = [replace(s, run_dir=str(Path(store) / Path(s.run_dir).name)) for s in specs]
    refs = {remote.remote(s, store): s for s in specs}
    results: list[TrialResult] = []
    done0, total = _progress(specs_seen) if store else (0, max(len(specs), 1))
    bar = tqdm(total=max(total, 1), initial=done0, unit="step" if store else "trial", disable=not progress, dynamic_ncols=True,
               desc=f"{study.name} (ray)")
    pending = list(refs)
    while pending:
        finished, pending = ray.wait(pending, num_returns=len(pending), timeout=2.0)
        for ref in finished:
            spec, out = refs[ref], ray.get(ref)  # a failed trial raises here, with its own message
            if isinstance(out, Skipped):
                bar.write(f"skipped {out.name} seed {out.seed}: {out.why}")
                continue
            write_record(spec, out)
            results.append(out.result)
        bar.n = min(_progress(specs_seen)[0], total) if store else len(specs) - len(pending)
        bar.set_postfix_str(f"trials done {len(results)}/{len(specs)}, running or queued {len(pending)}")
        bar.refresh()
    bar.close()
    return results
