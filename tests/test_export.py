"""Export: ONNX checked in onnxruntime, and the NumPy-only forward pass of docs/export.md."""

import re
from pathlib import Path

import numpy as np
import pytest
import torch

from softland import export
from softland.policy import load_policy

ROOT = Path(__file__).resolve().parents[1]
POLICIES = [ROOT / "results" / "policies" / f"{name}_seed0.pt" for name in ("sac-tuned", "td3-tuned")]


def _docs_forward_pass():
    """The python block of docs/export.md, run as a user would paste it."""
    block = re.search(r"```python\n(.*?)```", (ROOT / "docs" / "export.md").read_text(), re.S).group(1)
    namespace = {}
    exec(compile(block, "docs/export.md", "exec"), namespace)
    return namespace["load_actor"], namespace["act"]


@pytest.mark.parametrize("policy_file", POLICIES, ids=lambda p: p.stem)
def test_the_npz_forward_pass_of_the_docs_equals_the_torch_actor(policy_file, tmp_path):
    out = tmp_path / "actor.npz"
    assert export.main([str(policy_file), "--format", "npz", "--out", str(out)]) == 0
    load_actor, act = _docs_forward_pass()
    layers, meta = load_actor(out)
    policy = load_policy(policy_file)
    assert (meta["algo"], meta["obs_dim"], meta["act_dim"]) == (policy.algo, policy.obs_dim, 6)
    obs = np.random.default_rng(1).standard_normal((1000, policy.obs_dim)).astype(np.float32)
    np.testing.assert_allclose(act(obs, layers), policy(obs), atol=1e-5, rtol=0)


@pytest.mark.parametrize("name", ["sac-tuned_seed0", "td3_seed0", "ddpg-tuned_seed0"])  # td3_seed0: the largest difference seen
def test_onnx_export_has_a_dynamic_batch_and_matches_torch(name, tmp_path, capsys):
    ort = pytest.importorskip("onnxruntime")
    pytest.importorskip("onnxscript")
    out, path = tmp_path / "actor.onnx", ROOT / "results" / "policies" / f"{name}.pt"
    assert export.main([str(path), "--format", "onnx", "--out", str(out)]) == 0
    assert "max |onnxruntime - torch|" in capsys.readouterr().out
    session = ort.InferenceSession(str(out), providers=["CPUExecutionProvider"])
    policy = load_policy(path)
    exact = export.Float64Actor(policy.actor).actor
    for batch in (1, 7, 1000):  # the batch axis is dynamic
        obs = np.random.default_rng(batch).standard_normal((batch, policy.obs_dim)).astype(np.float32)
        (action,) = session.run(None, {"obs": obs})
        assert action.shape == (batch, 6) and action.dtype == np.float32
        with torch.no_grad():
            assert np.abs(action - exact(torch.from_numpy(obs).double()).numpy()).max() <= 1e-5  # the bound
        assert np.abs(action - policy(obs)).max() <= 1e-4  # the float32 torch actor's own rounding (up to 1.6e-5 seen)


def test_export_of_a_missing_or_hostile_file_is_one_line_and_writes_nothing(tmp_path, capsys):
    hostile = tmp_path / "hostile.pt"
    hostile.write_bytes(b"\x80\x04not a softland file")
    for src in (tmp_path / "missing.pt", hostile):
        assert export.main([str(src), "--format", "npz", "--out", str(tmp_path / "x.npz")]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and err.startswith("error:") and str(src) in err
    assert not (tmp_path / "x.npz").exists()
