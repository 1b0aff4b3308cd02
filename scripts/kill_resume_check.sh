#!/usr/bin/env bash
# kill -9 in the middle of a run, resume it, and compare its final checkpoint with the same run's uninterrupted:
# the agent (networks, targets, optimisers), the replay buffer, the env (states, generators) and the loop's
# counters must be identical. Checkpoints every EVERY env steps (default 10,000); the kill comes DELAY seconds
# after the run's progress.json first reports KILL_AFTER steps or more.
# Usage, from the repository root: bash scripts/kill_resume_check.sh [CONFIG STEPS KILL_AFTER DELAY]
#   (default: experiments/sac-budget.yaml 30000 20000 10; OUT=runs/killcheck, EVERY=10000)
set -euo pipefail
CONFIG=${1:-experiments/sac-budget.yaml}; STEPS=${2:-30000}; KILL=${3:-20000}; DELAY=${4:-10}
OUT=${OUT:-runs/killcheck}; EVERY=${EVERY:-10000}
if [ -e "$OUT" ]; then echo "error: $OUT exists: remove it or give another OUT=" >&2; exit 2; fi
mkdir -p "$OUT"
PY=.venv/bin/python
ARGS=(--config "$CONFIG" --steps "$STEPS" --set train.checkpoint_every="$EVERY" --no-progress)
$PY -m softland.train "${ARGS[@]}" --run-dir "$OUT/whole" > "$OUT/whole.log" 2>&1
$PY -m softland.train "${ARGS[@]}" --run-dir "$OUT/killed" > "$OUT/killed.log" 2>&1 &
PID=$!
until [ -f "$OUT/killed/progress.json" ] && $PY -c "import json,sys; sys.exit(json.load(open('$OUT/killed/progress.json'))['step'] < $KILL)" 2>/dev/null; do sleep 1; done
sleep "$DELAY"  # progress.json is written every log_every steps: kill between two of them
kill -9 $PID; wait $PID 2>/dev/null || true
echo "killed after step $($PY -c "import json; print(json.load(open('$OUT/killed/progress.json'))['step'])") (the last progress.json), with checkpoints every $EVERY"
$PY -m softland.train --resume "$OUT/killed" --no-progress > "$OUT/resumed.log" 2>&1
head -1 "$OUT/resumed.log"  # "resuming ... from step K of STEPS": the kill came before the end
$PY - "$OUT" <<'PYEOF'
import sys
from pathlib import Path
import numpy as np, torch
from softland.checkpoint import load_file
from softland.trainer_state import CHECKPOINT_FORMAT
out = Path(sys.argv[1])
def leaves(x, path=""):
    if isinstance(x, dict):
        for k in sorted(x, key=str):
            yield from leaves(x[k], f"{path}/{k}")
    elif isinstance(x, (list, tuple)):
        for i, v in enumerate(x):
            yield from leaves(v, f"{path}/{i}")
    else:
        yield path, x
def same(a, b):
    if isinstance(a, torch.Tensor):
        return isinstance(b, torch.Tensor) and a.shape == b.shape and torch.equal(a, b)
    if isinstance(a, np.ndarray):
        return isinstance(b, np.ndarray) and np.array_equal(a, b)
    return a == b
whole, killed = (load_file(out / d / "checkpoint.pt", CHECKPOINT_FORMAT) for d in ("whole", "killed"))
failed = False
skip = {"trainer": ("/wall_s",)}  # the training wall-clock differs by construction
for part in ("agent", "buffer", "env", "trainer"):
    a, b = dict(leaves(whole[part])), dict(leaves(killed[part]))
    diff = [k for k in a if k not in skip.get(part, ()) and (k not in b or not same(a[k], b[k]))]
    n = sum(v.numel() for v in a.values() if isinstance(v, torch.Tensor))
    print(f"{part}: {len(a)} entries, {n} tensor values, {'identical' if not diff and a.keys() == b.keys() else 'DIFFERENT: ' + ', '.join(diff[:5])}"
          + (f" (but {', '.join(skip[part])})" if part in skip else ""))
    failed |= bool(diff) or a.keys() != b.keys()
sys.exit(1 if failed else 0)
PYEOF
