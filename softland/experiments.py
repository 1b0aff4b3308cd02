"""The study runner: every (trial, seed) of a study YAML trained, evaluated and reported.

    python -m softland.experiments experiments/paper.yaml [--quick] [--workers N] [--report-only]
    python -m softland.experiments experiments/paper.yaml --executor ray [--address ADDR] [--storage DIR]

This is its CLI; the parts are in :mod:`softland.study`. Each trial is a pure function of plain
data (:func:`softland.study.trial.train_and_evaluate`: a spec in, its record as data out), so
the executor can be local worker processes (the default, one torch thread each) or Ray tasks on
a cluster (the ``ray`` extra; docs/scale-out.md). Reruns skip finished trials and resume
interrupted ones from their checkpoints.

A trial trains in its run directory (scratch: checkpoints, tensorboard) and leaves a
*record* under ``results_dir/trials/NAME-seedK/`` plus its policy under ``results_dir/policies/``
(:mod:`softland.study.records`). A record made from other inputs than the study's now, or beside
another policy, is an error, never silently reused.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace
from pathlib import Path

from softland.checkpoint import CheckpointError, check_output_path
from softland.config import ConfigError, shipped_names
from softland.runconfig import MAX_SEED
from softland.study.config import StudyConfig, TrialSpec, load_study, plan_trials
from softland.study.executors import run_study, run_study_ray
from softland.study.records import StaleRecordError, TrialResult, finished_results
from softland.study.trial import check_resumable
from softland.version import __version__


def main(argv: list[str] | None = None) -> int:
    ap = _parser()
    args = ap.parse_args(argv)
    refused = _refuse_arguments(ap, args)
    if refused is not None:
        return refused
    try:
        study, base, specs = _plan(args)
    except (ConfigError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    unknown = set(args.trials or ()) - {s.name for s in specs}
    if unknown:
        print(f"error: no trial named {sorted(unknown)} in {args.study}", file=sys.stderr)
        return 2
    try:
        results, missing = _run_missing_trials(args, study, base, specs)
    except (StaleRecordError, ConfigError, CheckpointError, OSError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    from softland.report import write_report

    out = write_report(study, base, results, missing)
    print(table5_section(out.read_text()))
    print(f"report: {out}")
    return 0


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="python -m softland.experiments", description=" ".join(__doc__.split("\n\n")[0].split()))
    ap.add_argument("--version", action="version", version=f"%(prog)s (softland) {__version__}")
    ap.add_argument("study", help=f"a study YAML, or a shipped one by name ({', '.join(shipped_names('study'))}); a shipped one by "
                    "name writes its runs and results under the working directory, as a clone does")
    ap.add_argument("--quick", action="store_true", help="the same pipeline on the study's tiny budgets")
    ap.add_argument("--workers", type=int, help="parallel trials (default: the study's)")
    ap.add_argument("--seeds", type=int, nargs="+", help="run only these seeds; the report still shows every finished one")
    ap.add_argument("--trials", nargs="+", metavar="NAME", help="run only these trials; the report still shows every finished one")
    ap.add_argument("--report-only", action="store_true", help="train nothing; rewrite the report from finished trials")
    ap.add_argument("--no-progress", action="store_true", help="no tqdm bar")
    ap.add_argument("--executor", choices=("local", "ray"), default="local",
                    help="local worker processes (default) or Ray tasks (the ray extra; docs/scale-out.md)")
    ap.add_argument("--address", help="with --executor ray: the cluster to join (e.g. auto, or host:6379); default: a local Ray")
    ap.add_argument("--storage", type=Path, help="with --executor ray: run directories on storage every worker sees, so that "
                    "a retried trial resumes from its checkpoint (default: local scratch, a retry restarts)")
    return ap


def _refuse_arguments(ap: argparse.ArgumentParser, args: argparse.Namespace) -> int | None:
    """Exit status 2 where Ray is asked for but missing; flags out of range end through ``ap.error``."""
    if args.executor == "ray":
        try:
            import ray  # noqa: F401
        except ImportError:
            print("error: --executor ray needs Ray: pip install 'softland-rl[ray]'", file=sys.stderr)
            return 2
    elif args.address or args.storage:
        ap.error("--address and --storage are for --executor ray")
    if args.workers is not None and not 1 <= args.workers <= 1024:
        ap.error(f"--workers must be in [1, 1024], got {args.workers}")
    if args.seeds and not all(0 <= s <= MAX_SEED - 16 for s in args.seeds):
        ap.error(f"--seeds must be in [0, {MAX_SEED - 16}], got {args.seeds}")
    return None


def _plan(args: argparse.Namespace) -> tuple[StudyConfig, Path, list[TrialSpec]]:
    """(the study, its directory, its trial specs); where it writes is checked writable before any work."""
    study, base = load_study(args.study, args.quick)
    if args.seeds:  # seeds outside the study's list join it; the report keeps every finished trial
        study = replace(study, seeds=tuple(study.seeds) + tuple(s for s in dict.fromkeys(args.seeds) if s not in study.seeds))
    specs = plan_trials(study, base)
    if not args.report_only:  # where the records, the runs and (Ray) the shared run directories go: writable, before any work
        check_output_path(base / study.results_dir, "results_dir", directory=True)
        check_output_path(base / study.runs_dir, "runs_dir", directory=True)
        if args.storage is not None:
            check_output_path(args.storage, "--storage", directory=True)
    return study, base, specs


def _run_missing_trials(args: argparse.Namespace, study: StudyConfig, base: Path,
                        specs: list[TrialSpec]) -> tuple[list[TrialResult], list[TrialSpec]]:
    """Run the chosen unfinished trials (none with --report-only); then (finished results, specs still missing)."""
    _, missing = finished_results(specs)  # checks every record against the study before training
    if not args.report_only:
        chosen = [s for s in missing if (not args.trials or s.name in args.trials) and (not args.seeds or s.seed in args.seeds)]
        check_resumable(chosen)
        if args.executor == "ray":
            run_study_ray(study, chosen, args.address, args.storage, args.workers, not args.no_progress)
        else:
            run_study(study, chosen, args.workers, not args.no_progress)
    results, missing = finished_results(specs)
    if not results:
        raise OSError(f"no trial of {args.study} has a record in {(Path(base) / study.results_dir).resolve()} yet: run the study first")
    return results, missing


def table5_section(report: str) -> str:
    """The report's Table 5, from its heading to the next one: what a finished study prints."""
    lines = report.splitlines()
    start = next((i for i, line in enumerate(lines) if line.startswith("## Table 5")), None)
    if start is None:
        return ""
    end = next((i for i in range(start + 1, len(lines)) if lines[i].startswith("## ")), len(lines))
    return "\n".join(lines[start:end]).rstrip()


if __name__ == "__main__":
    try:
        sys.exit(main())
    except KeyboardInterrupt:
        print("interrupted: finished trials keep their records and the others their checkpoints; the same command goes on", file=sys.stderr)
        sys.exit(130)
