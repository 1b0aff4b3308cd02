"""Export a policy's deterministic actor for use outside PyTorch.

    python -m softland.export POLICY --format onnx --out actor.onnx   # needs the export extra
    python -m softland.export POLICY --format npz --out actor.npz     # NumPy only

ONNX: input ``obs`` (batch, obs_dim) float32, output ``action`` (batch, act_dim) in [-1, 1], the
batch axis dynamic, the layers computed in float64 inside; the export is checked in onnxruntime
on 1,000 random observations against the torch actor in float64 (the float32 actor's own
rounding reaches 1.6e-5 on the committed policies, see docs/export.md).
NPZ: the layers ``w0, b0, w1, b1, ...`` of the action path (ReLU between them, tanh after the
last) and ``meta``, a JSON string (algorithm, sizes, the scenario); ``docs/export.md`` has the
whole NumPy forward pass, which a test runs against the torch actor.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
import torch

from softland.agents.networks import DeterministicActor, GaussianActor
from softland.checkpoint import CheckpointError, WriteError, check_output_path, write_bytes_atomic
from softland.policy import LoadedPolicy, load_policy
from softland.version import __version__

CHECK_OBSERVATIONS = 1000
TOLERANCE = 1e-5  # max |onnxruntime - torch (float64)| over the check


class Float64Actor(torch.nn.Module):
    """The actor with float64 layers between a float32 input and a float32 output."""

    def __init__(self, actor: torch.nn.Module):
        import copy

        super().__init__()
        self.actor = copy.deepcopy(actor).double().eval()

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return self.actor(obs.double()).float()


def action_layers(actor: torch.nn.Module) -> list[tuple[np.ndarray, np.ndarray]]:
    """(W (in, out), b (out,)) of each layer from observation to pre-tanh action."""
    if isinstance(actor, DeterministicActor):
        nets = [(actor.net, 0)]
    elif isinstance(actor, GaussianActor):  # the mean path mu(s): member 0 of the heads
        nets = ([(actor.trunk, 0)] if actor.trunk is not None else []) + [(actor.heads, 0)]
    else:
        raise TypeError(f"cannot export an actor of type {type(actor).__name__}")
    return [(w[k].detach().numpy().copy(), b[k, 0].detach().numpy().copy())
            for net, k in nets for w, b in zip(net.weights, net.biases)]


def _meta(policy: LoadedPolicy) -> dict:
    from softland.config import to_dict

    return {"algo": policy.algo, "obs_dim": policy.obs_dim, "act_dim": policy.act_dim, "gym_env": policy.gym_env,
            "scenario": to_dict(policy.scenario) if policy.scenario is not None else None}


def export_npz(policy: LoadedPolicy, out: Path) -> None:
    import io

    arrays = {f"{k}{i}": a for i, layer in enumerate(action_layers(policy.actor)) for k, a in zip("wb", layer)}
    buf = io.BytesIO()
    np.savez(buf, meta=np.array(json.dumps(_meta(policy))), **arrays)
    write_bytes_atomic(out, [buf.getvalue()])


def export_onnx(policy: LoadedPolicy, out: Path) -> tuple[float, float]:
    """Write the ONNX actor; return its max |difference| on the check observations from the torch
    actor in float64 (held to TOLERANCE) and from the float32 torch actor the policy flies."""
    import logging
    import warnings

    import onnxruntime

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FutureWarning)  # torch's own exporter internals
        logging.getLogger("torch.onnx").setLevel(logging.ERROR)  # "torchvision is not installed" is not ours to say
        actor = Float64Actor(policy.actor).eval()  # no dropout or batch norm, but torch.onnx warns of training mode
        program = torch.onnx.export(actor, (torch.zeros(2, policy.obs_dim),), input_names=["obs"], output_names=["action"],
                                    dynamic_shapes=({0: torch.export.Dim("batch")},), dynamo=True, verbose=False)
    data = program.model_proto.SerializeToString()
    session = onnxruntime.InferenceSession(data, providers=["CPUExecutionProvider"])
    obs = np.random.default_rng(0).standard_normal((CHECK_OBSERVATIONS, policy.obs_dim)).astype(np.float32)
    got = session.run(None, {"obs": obs})[0]
    with torch.no_grad():
        exact = actor.actor(torch.from_numpy(obs).double()).numpy()
    diff, diff32 = float(np.abs(got - exact).max()), float(np.abs(got - policy(obs)).max())
    if not diff <= TOLERANCE:
        raise RuntimeError(f"the ONNX actor differs from torch by {diff:.2e} > {TOLERANCE:g}; nothing written")
    write_bytes_atomic(out, [data])
    return diff, diff32


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m softland.export", description=" ".join(__doc__.split("\n\n")[0].split()))
    ap.add_argument("--version", action="version", version=f"%(prog)s (softland) {__version__}")
    ap.add_argument("policy", type=Path, help="a policy file, or a run directory (its policy.pt)")
    ap.add_argument("--format", choices=("onnx", "npz"), required=True)
    ap.add_argument("--out", type=Path, required=True)
    args = ap.parse_args(argv)
    if args.format == "onnx":
        try:
            import onnxruntime  # noqa: F401
            import onnxscript  # noqa: F401
        except ImportError as e:
            print(f"error: --format onnx needs the export extra (pip install 'softland-rl[export]'): {e}", file=sys.stderr)
            return 2
    try:
        check_output_path(args.out, "--out", inputs=(args.policy, args.policy / "policy.pt" if args.policy.is_dir() else None))
        policy = load_policy(args.policy)
    except (CheckpointError, OSError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    try:
        if args.format == "npz":
            export_npz(policy, args.out)
            print(f"wrote {args.out}: {len(action_layers(policy.actor))} layers, {policy.obs_dim} observations -> {policy.act_dim} actions")
        else:
            diff, diff32 = export_onnx(policy, args.out)
            print(f"wrote {args.out}: max |onnxruntime - torch| = {diff:.1e} on {CHECK_OBSERVATIONS} random observations "
                  f"({diff32:.1e} from the float32 torch actor, its own rounding)")
    except (WriteError, RuntimeError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
