"""Property: a randomly mutated scenario or run config is either refused with a message that
names a key, or flies 100 env steps with finite observations, actions and rewards."""

import copy
import math
import tempfile
from dataclasses import replace
from pathlib import Path

import numpy as np
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from softland.config import ConfigError, from_dict
from softland.env.vector import VectorLanderEnv
from softland.runconfig import EXPERIMENTS_DIR, SelectionConfig, from_mapping, resolve
from softland.scenario import ScenarioConfig

SCENARIO = yaml.safe_load((EXPERIMENTS_DIR / "scenarios" / "paper.yaml").read_text())
RUN = yaml.safe_load((EXPERIMENTS_DIR / "sac.yaml").read_text())

REPLACEMENTS = ["text", "", True, None, [], {}, [1, 2], 0, -1, 10**20, 1e300, -1e300, 1e-300, math.inf, -math.inf, math.nan]
SCALES = [-1.0, 1e6, 1e12, 1e-6, 1e-12, 2.0, 0.5]


def _paths(node, prefix=()):
    """Every key path and list index of a YAML tree, sections included."""
    out = []
    items = node.items() if isinstance(node, dict) else enumerate(node) if isinstance(node, list) else ()
    for k, v in items:
        out.append(prefix + (k,))
        out.extend(_paths(v, prefix + (k,)))
    return out


def _get_parent(tree, path):
    node = tree
    for k in path[:-1]:
        node = node[k]
    return node


@st.composite
def mutants(draw, base):
    tree = copy.deepcopy(base)
    for _ in range(draw(st.integers(1, 3))):
        paths = _paths(tree)
        if not paths:
            break
        path = draw(st.sampled_from(paths))
        parent = _get_parent(tree, path)
        key = path[-1]
        kind = draw(st.sampled_from(["replace", "scale", "delete", "extra"]))
        if kind == "replace":
            parent[key] = draw(st.sampled_from(REPLACEMENTS))
        elif kind == "scale":
            value = parent[key]
            factor = draw(st.sampled_from(SCALES))
            if isinstance(value, bool) or not isinstance(value, (int, float, list)):
                parent[key] = factor
            elif isinstance(value, list):
                parent[key] = [v * factor if isinstance(v, (int, float)) and not isinstance(v, bool) else v for v in value]
            else:
                parent[key] = type(value)(value * factor) if isinstance(value, float) else value * factor
        elif kind == "delete" and isinstance(parent, dict):
            del parent[key]
        elif isinstance(parent, dict):
            parent[draw(st.sampled_from(["bogus", "t_mni", "seeed"]))] = 1
    return tree


def _assert_names_a_key(error: ConfigError):
    assert error.key, f"refused without naming a key: {error}"
    assert str(error).startswith(error.key + ":")
    assert "\n" not in str(error)


def _assert_finite(*arrays):
    for a in arrays:
        assert np.isfinite(a).all(), a


@settings(max_examples=150, deadline=None, derandomize=True)
@given(mutants(SCENARIO))
def test_a_mutated_scenario_is_refused_by_key_or_flies_finite(data):
    try:
        scenario = from_dict(ScenarioConfig, data)
    except ConfigError as e:
        _assert_names_a_key(e)
        return
    env = VectorLanderEnv(4, scenario)
    obs, _ = env.reset(seed=0)
    rng = np.random.default_rng(0)
    _assert_finite(obs)
    for _ in range(100):
        obs, reward, terminated, truncated, info = env.step(rng.uniform(-1, 1, (4, 6)))
        _assert_finite(obs, reward, env.state)


@settings(max_examples=25, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(mutants(RUN))
def test_a_mutated_run_config_is_refused_by_key_or_trains_finite(data):
    from softland.trainer import Trainer

    try:
        cfg = from_mapping(resolve(data, EXPERIMENTS_DIR))
        # 100 steps of what the mutant asks for: updates start after at most 50 warm-up steps
        cfg = replace(cfg, train=replace(cfg.train, total_steps=100, warmup_steps=min(cfg.train.warmup_steps, 50), eval_every=0,
                                         selection=SelectionConfig(), checkpoint_every=0))
    except ConfigError as e:
        _assert_names_a_key(e)
        return
    with tempfile.TemporaryDirectory() as tmp:
        trainer = Trainer(cfg, Path(tmp) / "run", progress=False)
        trainer.run()
        b, n = trainer.buffer, len(trainer.buffer)
        assert n == 100
        _assert_finite(b.obs[:n], b.next_obs[:n], b.act[:n], b.rew[:n])
        _assert_finite(*(p.detach().numpy() for m in trainer.agent.modules().values() for p in m.parameters()))
