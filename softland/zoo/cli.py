"""The zoo's cards, from a study's records (in a clone), and ``python -m softland.zoo``."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from softland.checkpoint import sha256_of, write_json
from softland.config import EXPERIMENTS_DIR
from softland.stats import wilson_interval
from softland.version import __version__
from softland.zoo import CARDS, card, cards, describe
from softland.zoo import __doc__ as ZOO_DOC


def _table5_card(t5: dict) -> dict:
    return {"episodes": t5["episodes"], "landed": t5["outcomes"]["landed"],
            "ci95": [round(x, 4) for x in wilson_interval(t5["outcomes"]["landed"], t5["episodes"])],
            "landing_error_median_m": t5["landing_error_m"]["median"] and round(t5["landing_error_m"]["median"], 3)}


def _task(scenario: dict) -> str:
    from softland.config import from_dict
    from softland.scenario import DispersionConfig

    task = "the precision task" if scenario["reference"]["mode"] == "optimal" else "the paper's task"
    if from_dict(DispersionConfig, scenario["dispersions"]).active:
        task += " under a dispersion campaign"
    return task


def write_cards(study: Path = EXPERIMENTS_DIR / "paper.yaml", out: Path = CARDS) -> dict:
    """Write to ``out`` the cards of every policy the study's records hold, from those records (in a clone),
    and of every other policy in the study's ``policies/`` that a shipped run config of its row's name made
    (:func:`_off_study_card`)."""
    from softland.study.config import load_study, plan_trials
    from softland.study.records import finished_results

    loaded, base = load_study(study)
    specs = [s for s in plan_trials(loaded, base) if s.config is not None]
    done, _ = finished_results(specs)
    entries = {t.name: t for t in loaded.trials}
    written = {}
    by_key = {(r.name, r.seed): r for r in done}
    for spec in specs:
        result = by_key.get((spec.name, spec.seed))
        if result is None:
            continue
        name = Path(spec.policy_path).stem
        written[name] = {
            "algo": spec.config["algo"], "task": _task(spec.scenario), "config": entries[spec.name].config,
            "overrides": list(entries[spec.name].overrides), "seed": spec.seed,
            "env_steps": result.train.env_steps if result.train else None, "table5": _table5_card(result.table5),
            "sha256": sha256_of(spec.policy_path),
        }
    results_dir = (base / loaded.results_dir).resolve()
    for path in sorted((results_dir / "policies").glob("*_seed*.pt")):  # a study row's policy has its card from its record
        row, _, seed = path.stem.rpartition("_seed")
        if path.stem not in written and row not in entries and seed.isdigit() and (EXPERIMENTS_DIR / f"{row}.yaml").is_file():
            written[path.stem] = _off_study_card(path, row, int(seed), loaded, results_dir / "zoo")
    write_json(out, {"policies": written})
    return written


def _off_study_card(path: Path, row: str, seed: int, study, records_dir: Path) -> dict:
    """The card of a committed policy that no study row trained (a fine-tuned one, say): its Table 5
    is its flight on the study's Table 5 landers under its own scenario, dispersions included (as a
    study row flies it), kept in ``records_dir`` with what it was made from and flown again only when
    the policy, its scenario, the landers or the kernel change."""
    from softland.checkpoint import KeyedRecords
    from softland.config import to_dict
    from softland.evaluate import plan_cache, run_episodes, summarize_landings
    from softland.policy import load_policy
    from softland.runconfig import load_run_config
    from softland.scenario import scenario_differences

    cfg = load_run_config(EXPERIMENTS_DIR / f"{row}.yaml")
    policy = load_policy(path)
    scenario = to_dict(policy.scenario)
    from softland.env.vector import resolve_kernel

    inputs = {"policy_sha256": sha256_of(path), "scenario": scenario, "episodes": study.eval_episodes, "seed": study.eval_seed,
              "kernel": resolve_kernel("auto")}  # the step as it runs here: a record of the other is flown again
    records = KeyedRecords(records_dir, "zoo-table5", 1, scenario_differences)
    t5 = records.load(inputs, check=lambda r: None if r["episodes"] == study.eval_episodes else "another number of landers", name=path.stem)
    if t5 is None:
        plans = plan_cache() if policy.scenario.reference.mode == "optimal" else None
        res = run_episodes(policy.scenario, lambda env: policy, study.eval_episodes, study.eval_seed, plan_memo=plans, kernel=inputs["kernel"])
        t5 = summarize_landings(res)
        records.save(inputs, t5, name=path.stem)  # a flight that cannot be kept still makes its card
    return {"algo": policy.algo, "task": _task(scenario), "config": f"{row}.yaml", "overrides": [], "seed": seed,
            "env_steps": cfg.train.total_steps, "init_from": cfg.train.init_from and cfg.train.init_from.format(seed=seed),
            "table5": _table5_card(t5), "sha256": inputs["policy_sha256"]}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m softland.zoo", description=" ".join(ZOO_DOC.split("\n\n")[0].split()))
    ap.add_argument("--version", action="version", version=f"%(prog)s (softland) {__version__}")
    ap.add_argument("name", nargs="?", help="one policy's card (default: every card)")
    ap.add_argument("--write", action="store_true", help="in a clone: write the cards from the study's records")
    args = ap.parse_args(argv)
    try:
        if args.write:
            print(f"{CARDS}: {len(write_cards())} cards")
            return 0
        for name, c in ([(args.name, card(args.name))] if args.name else cards().items()):
            print(describe(name, c))
    except (OSError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    return 0
