"""The README's examples run as written."""

import contextlib
import io
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _block_after(marker: str) -> str:
    text = (ROOT / "README.md").read_text()
    return re.search(re.escape(marker) + r".*?```python\n(.*?)```", text, re.S).group(1)


def test_the_custom_hook_example_runs_and_its_hook_is_called(tmp_path, monkeypatch):
    code = _block_after("<!-- hook-example")
    assert len(code.strip().splitlines()) <= 12
    monkeypatch.chdir(tmp_path)
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(code, "README.md", "exec"), {"__name__": "readme"})
    lines = [line for line in out.getvalue().splitlines() if "median fuel" in line]
    assert [line.split(":")[0] for line in lines] == ["step 1000", "step 2000"]
    assert all(float(line.split()[-2]) > 0 for line in lines)
    assert (tmp_path / "runs" / "fuel-log" / "policy.pt").exists()


def test_the_recovery_example_prints_what_the_readme_says(monkeypatch):
    code = _block_after("<!-- recovery-example")
    monkeypatch.chdir(ROOT)
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(code, "README.md", "exec"), {"__name__": "readme"})
    # what the README prints, within docs/reproducibility.md's outcome tolerance (landed within 2) on another CPU
    text = (ROOT / "README.md").read_text()
    lines = out.getvalue().splitlines()
    assert [line.split(":")[0] for line in lines] == ["the policy alone", "handed to the recovery"]
    stated = [int(k) for k in re.search(r"this prints (\d+) and (\d+) of 30", text).groups()]
    assert stated == [0, 27]
    for line, k in zip(lines, stated):
        landed = int(re.search(r": (\d+) of 30 landed", line).group(1))
        assert abs(landed - k) <= 2, (line, k)


def test_the_policy_example_flies_a_committed_policy_on_its_own_env(monkeypatch):
    import pytest

    pytest.importorskip("gymnasium")
    pytest.importorskip("cvxpy")
    code = _block_after("<!-- policy-example")
    monkeypatch.chdir(ROOT)
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(code, "README.md", "exec"), {"__name__": "readme"})
    # one chaotic learned flight: on another CPU it may end otherwise (docs/reproducibility.md, level 3), so only its form is held
    assert re.fullmatch(r"(landed|failed) \d+\.\d+ m from the target\n", out.getvalue()), out.getvalue()
