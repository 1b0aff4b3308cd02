"""docs/architecture.md stays true: every module is in its layer table, and no module imports
one of a higher layer."""

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _documented_layers() -> dict[str, int]:
    layers = {}
    for line in (ROOT / "docs" / "architecture.md").read_text().splitlines():
        m = re.match(r"\| (\d+) \| (.+?) \|", line)
        if m:
            for name in re.findall(r"`(softland[\w.]*)`", m.group(2)):
                layers[name] = int(m.group(1))
    return layers


def _imports() -> dict[str, set[str]]:
    out = {}
    for path in sorted((ROOT / "softland").rglob("*.py")):
        name = ".".join(path.relative_to(ROOT).with_suffix("").parts).removesuffix(".__init__")
        deps = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module and node.module.split(".")[0] == "softland":
                deps.add(node.module)
            elif isinstance(node, ast.Import):
                deps |= {a.name for a in node.names if a.name.split(".")[0] == "softland"}
        out[name] = deps - {name}
    return out


def test_every_module_is_documented_in_a_layer():
    layers, modules = _documented_layers(), _imports()
    assert set(modules) == set(layers), (set(modules) ^ set(layers))


def test_no_module_imports_a_higher_layer():
    layers = _documented_layers()
    upward = [(m, d) for m, deps in _imports().items() for d in deps if layers[d] > layers[m]]
    assert not upward, upward


def test_the_training_loop_knows_no_lander():
    imports = _imports()
    for module in ("softland.trainer", "softland.trainer_state"):
        assert not {d for d in imports[module] if d.startswith(("softland.env", "softland.sim", "softland.scenario"))}, module
    assert "softland.trainer" not in imports["softland.trainer_state"]


def test_the_house_limits_hold():
    """No function over 60 lines, no class over 200 (docs/architecture.md)."""
    over = []
    for path in sorted((ROOT / "softland").rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            limit = 200 if isinstance(node, ast.ClassDef) else 60 if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) else None
            if limit is not None and node.end_lineno - node.lineno + 1 > limit:
                over.append(f"{path.relative_to(ROOT)}: {node.name}, {node.end_lineno - node.lineno + 1} lines")
    assert not over, over


ENV_INTERNALS = {"state", "time", "dispersed", "wind", "plans", "plan", "last_action", "draws", "retired", "dispersions", "memory",
                 "body", "commands", "frames"}


def _env_reads(path: Path) -> list[str]:
    """Where a module reads an env's state (``env.state``, ``self.env.time``, ``lander.dispersed``, ``env._x``)."""
    reads = []
    for node in ast.walk(ast.parse(path.read_text())):
        if not isinstance(node, ast.Attribute) or not (node.attr in ENV_INTERNALS or node.attr.startswith("_")):
            continue
        owner = node.value
        name = owner.attr if isinstance(owner, ast.Attribute) else owner.id if isinstance(owner, ast.Name) else None
        if name in ("env", "lander", "core"):
            reads.append(f"{path.relative_to(ROOT)}:{node.lineno}: {ast.unparse(node)}")
    return reads


def test_no_module_outside_the_env_reads_its_state():
    """Controllers and evaluation take the truth the env hands out (softland.env.truth), never its attributes."""
    reads = [r for path in sorted((ROOT / "softland").rglob("*.py")) if "env" not in path.relative_to(ROOT).parts[1:2]
             for r in _env_reads(path)]
    assert not reads, reads


def test_the_env_read_check_finds_a_read():
    assert _env_reads(ROOT / "tests" / "test_env.py")  # the env's own tests read its state
