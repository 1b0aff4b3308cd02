"""The committed policies by name, each with a card: task, algorithm, Table 5 result, config.

    python -m softland.zoo                         # every card
    python -m softland.zoo sac-tuned_seed0         # one card
    python -m softland.zoo --write                 # in a clone: the cards again, from the study's records

``softland.zoo.load("sac-tuned_seed0")`` returns the policy (:func:`softland.load_policy`). In a
clone it is ``results/policies/NAME.pt``; elsewhere it is downloaded once from ``$SOFTLAND_ZOO_URL``
(a base URL under which ``NAME.pt`` lies, e.g. the repository's raw ``results/policies/``) into
the cache (``$SOFTLAND_CACHE/zoo``). Either way a file is used only if its SHA-256 is the card's.
The cards ship inside the package (``zoo.json`` beside the run configs).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import sys
import urllib.request
from pathlib import Path

from softland.checkpoint import sha256_of, write_bytes_atomic, write_json
from softland.config import EXPERIMENTS_DIR
from softland.stats import wilson_interval
from softland.version import __version__

CARDS = EXPERIMENTS_DIR / "zoo.json"
CLONE_POLICIES = EXPERIMENTS_DIR.parent / "results" / "policies"  # there only in a clone
MAX_BYTES = 20 << 20  # a policy is under 1 MB; a download is cut off far above that


def cards() -> dict[str, dict]:
    """Every committed policy's card, by name."""
    return json.loads(CARDS.read_text(encoding="utf-8"))["policies"]


def card(name: str) -> dict:
    known = cards()
    if name not in known:
        raise ValueError(f"no committed policy named {name!r}; the zoo has: {', '.join(known)}")
    return known[name]


def describe(name: str, c: dict) -> str:
    """One card as text."""
    t5 = c["table5"]
    tuned = f" (fine-tuned from {c['init_from']})" if c.get("init_from") else ""
    return (f"{name}: {c['algo']} on {c['task']}, trained {c['env_steps']} env steps{tuned} with `{c['config']}`"
            f"{(' ' + ' '.join(c['overrides'])) if c['overrides'] else ''}; Table 5: {t5['landed']}/{t5['episodes']} landed "
            f"(95% Wilson [{t5['ci95'][0]:.1%}, {t5['ci95'][1]:.1%}]), landing error median "
            f"{'–' if t5['landing_error_median_m'] is None else t5['landing_error_median_m']} m; "
            f"sha256 {c['sha256'][:16]}…")


def load(name: str, url: str | None = None):
    """The committed policy ``name``: a clone's file, else the cached download, else downloaded now
    from ``url`` (default ``$SOFTLAND_ZOO_URL``); only a file whose SHA-256 is the card's is used."""
    from softland.evaluate import cache_dir
    from softland.policy import load_policy

    want = card(name)["sha256"]
    cached = cache_dir("zoo") / f"{name}.pt"
    other = []
    for path in (CLONE_POLICIES / f"{name}.pt", cached):
        if path.is_file():
            if sha256_of(path) == want:
                return load_policy(path)
            other.append(str(path))
    base = url or os.environ.get("SOFTLAND_ZOO_URL")
    if not base:
        found = f" ({', '.join(other)} is another file: its SHA-256 is not the card's)" if other else ""
        raise ValueError(f"{name} is not in this installation{found}: set SOFTLAND_ZOO_URL to a base URL that holds {name}.pt "
                         "(the repository's raw results/policies/), or pass url=")
    with urllib.request.urlopen(f"{base.rstrip('/')}/{name}.pt", timeout=60) as response:  # noqa: S310 - the user's URL
        data = response.read(MAX_BYTES + 1)
    got = hashlib.sha256(data).hexdigest()
    if len(data) > MAX_BYTES or got != want:
        raise ValueError(f"{base.rstrip('/')}/{name}.pt is not the committed policy {name} (SHA-256 {got[:16]}…, the card's {want[:16]}…)")
    cached.parent.mkdir(parents=True, exist_ok=True)
    write_bytes_atomic(cached, [data])
    return load_policy(cached)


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
    for path in sorted((results_dir / "policies").glob("*_seed*.pt")):
        row, _, seed = path.stem.rpartition("_seed")
        if path.stem not in written and seed.isdigit() and (EXPERIMENTS_DIR / f"{row}.yaml").is_file():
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

    cfg = load_run_config(EXPERIMENTS_DIR / f"{row}.yaml")
    policy = load_policy(path)
    scenario = to_dict(policy.scenario)
    inputs = {"policy_sha256": sha256_of(path), "scenario": scenario, "episodes": study.eval_episodes, "seed": study.eval_seed,
              "kernel": "numpy"}  # the reference step, as the robustness cells fly: a record reads the same on any machine
    records = KeyedRecords(records_dir, "zoo-table5", 1)
    t5 = records.load(inputs, check=lambda r: None if r["episodes"] == study.eval_episodes else "another number of landers", name=path.stem)
    if t5 is None:
        plans = plan_cache() if policy.scenario.reference.mode == "optimal" else None
        res = run_episodes(policy.scenario, lambda env: policy, study.eval_episodes, study.eval_seed, plan_memo=plans, kernel="numpy")
        t5 = summarize_landings(res)
        records.write(inputs, t5, name=path.stem)
    return {"algo": policy.algo, "task": _task(scenario), "config": f"{row}.yaml", "overrides": [], "seed": seed,
            "env_steps": cfg.train.total_steps, "init_from": cfg.train.init_from and cfg.train.init_from.format(seed=seed),
            "table5": _table5_card(t5), "sha256": inputs["policy_sha256"]}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m softland.zoo", description=" ".join(__doc__.split("\n\n")[0].split()))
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


if __name__ == "__main__":
    sys.exit(main())
