"""A plain (not editable) install carries its run configs: train works from any directory."""

import shutil
import subprocess
import sys
import sysconfig
import venv
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.skipif(not (ROOT / "pyproject.toml").exists(), reason="needs the source tree")
def test_a_wheel_in_a_fresh_venv_trains_the_default_config_from_another_directory(tmp_path):
    src, wheels = tmp_path / "src", tmp_path / "wheels"  # built from a copy: the source tree gets no build/ of its own
    shutil.copytree(ROOT, src, ignore=shutil.ignore_patterns(".git", ".venv", "runs", "results", "build", "*.egg-info", "__pycache__"))
    subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "--no-build-isolation", "-w", str(wheels), str(src)],
                   check=True, capture_output=True)
    (wheel,) = wheels.glob("softland_rl-*.whl")  # the distribution softland-rl, the package softland
    fresh = tmp_path / "venv"
    venv.create(fresh)  # without a pip of its own: this one installs into it (--python)
    py = fresh / "bin" / "python"
    subprocess.run([sys.executable, "-m", "pip", "--python", str(py), "install", "-q", "--no-deps", "--no-index", str(wheel)],
                   check=True, capture_output=True)
    # torch, numpy, ... come from this venv's site-packages, listed after the fresh venv's own (which
    # holds the installed softland); a .pth line only adds a path, so no editable hook of ours runs
    site = subprocess.run([str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                          check=True, capture_output=True, text=True).stdout.strip()
    Path(site, "deps.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    where = subprocess.run([str(py), "-c", "import softland.config as c; print(c.__file__); print(c.EXPERIMENTS_DIR)"],
                           cwd=elsewhere, check=True, capture_output=True, text=True).stdout.split()
    assert where[0].startswith(str(fresh)) and where[1].startswith(str(fresh)) and where[1].endswith("configs"), where
    card = subprocess.run([str(py), "-m", "softland.zoo", "sac-tuned_seed0"], cwd=elsewhere, capture_output=True, text=True)
    assert card.returncode == 0 and "97/100 landed" in card.stdout, card.stderr  # the cards ship inside the wheel
    run = subprocess.run([str(py), "-m", "softland.train", "--algo", "sac", "--steps", "300", "--run-dir", "run", "--no-progress",
                          "--set", "env.sim.kernel=python"],  # the numba step would be compiled first (12 s)
                         cwd=elsewhere, capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    assert (elsewhere / "run" / "policy.pt").exists()
    assert "n_step: 3" in (elsewhere / "run" / "config.yaml").read_text()  # the tuned config, from inside the wheel


def test_every_command_says_its_version_and_install_hints_name_our_distribution(capsys):
    import importlib
    import re

    import softland
    from softland.version import __version__

    assert softland.__version__ == __version__
    for name in ("bench", "evaluate", "experiments", "export", "robustness", "sweep", "train", "visualize", "zoo"):
        with pytest.raises(SystemExit) as stop:
            importlib.import_module(f"softland.{name}" + (".cli" if name == "zoo" else "")).main(["--version"])
        assert stop.value.code == 0 and capsys.readouterr().out.strip() == f"python -m softland.{name} (softland) {__version__}"
    assert re.search(r'^name = "softland-rl"$', (ROOT / "pyproject.toml").read_text(), re.M)  # "softland" on the index is another project
    texts = [p.read_text() for p in [*(ROOT / "softland").rglob("*.py"), *(ROOT / "docs").glob("*.md"), ROOT / "README.md"]]
    assert not any(re.search(r"pip install '?softland[\[\s]", t) for t in texts)  # a bare name would install that project
    assert (ROOT / "LICENSE").read_text().startswith("MIT License") and (ROOT / "softland" / "py.typed").exists()


def test_every_command_describes_itself_in_whole_sentences_and_speaks_of_the_software_not_its_issues(capsys):
    import importlib
    import re

    planning = re.compile(r"\bissues?\b|\bsessions?\b", re.IGNORECASE)  # how it was planned, not what it does
    for name in ("bench", "evaluate", "experiments", "export", "robustness", "sweep", "train", "visualize", "zoo"):
        with pytest.raises(SystemExit):
            importlib.import_module(f"softland.{name}" + (".cli" if name == "zoo" else "")).main(["--help"])
        out = capsys.readouterr().out
        description = " ".join(out.split("\n\n")[1].split())
        assert description.endswith("."), (name, description)  # not cut mid-sentence
        assert not planning.search(out), name
    shipped = [*(ROOT / "experiments").glob("*.yaml"), *(ROOT / "experiments").glob("*/*.yaml")]
    user_docs = [ROOT / "README.md", ROOT / "docs" / "scale-out.md", ROOT / "docs" / "export.md"]
    for text in [ROOT / "results" / "report.md", ROOT / "results" / "robustness.md", *user_docs,
                 *(f for f in shipped if f.parent.name != "trials")]:  # experiments/trials/ records what was tried, and when
        found = planning.search(text.read_text())
        assert not found, f"{text.relative_to(ROOT)}: {found.group()!r}"


def test_every_relative_link_of_the_docs_points_at_a_file_that_exists():
    import re

    broken = []
    for md in [ROOT / "README.md", ROOT / "CHANGELOG.md", *(ROOT / "docs").glob("*.md"), *(ROOT / "results").glob("*.md")]:
        for target in re.findall(r"\[[^\]]*\]\(([^)\s]+)\)", md.read_text()):
            if not re.match(r"[a-z]+://|mailto:|#", target) and not (md.parent / target.split("#")[0]).exists():
                broken.append(f"{md.relative_to(ROOT)}: {target}")
    assert not broken, broken
