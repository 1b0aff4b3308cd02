"""The committed policies by name, each with a card: task, algorithm, Table 5 result, config.

    python -m softland.zoo                         # every card
    python -m softland.zoo sac-tuned_seed0         # one card
    python -m softland.zoo --write                 # in a clone: the cards again (softland.zoo.cli)

``softland.zoo.load("sac-tuned_seed0")`` returns the policy (:func:`softland.load_policy`). In a
clone it is ``results/policies/NAME.pt``; elsewhere it is downloaded once from ``$SOFTLAND_ZOO_URL``
(a base URL under which ``NAME.pt`` lies, e.g. the repository's raw ``results/policies/``) into
the cache (``$SOFTLAND_CACHE/zoo``). Either way a file is used only if its SHA-256 is the card's.
The cards ship inside the package (``zoo.json`` beside the run configs).
"""

from __future__ import annotations

import hashlib
import json
import os
import urllib.request

from softland.checkpoint import sha256_of, write_bytes_atomic
from softland.config import EXPERIMENTS_DIR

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
