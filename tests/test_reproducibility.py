"""docs/reproducibility.md, level 2: a lander's numbers do not depend on its batch or its kernel
beyond rounding; and the caches that check what they were made from (KeyedRecords, PlanCache)."""

import dataclasses
import json
import warnings

import numpy as np
import pytest

from softland.checkpoint import KeyedRecords
from softland.env import kernel as compiled
from softland.env.vector import VectorLanderEnv, resolve_kernel
from softland.scenario import load_dispersions

KERNELS = ["python"] + (["numba"] if compiled.AVAILABLE else [])
ROOT = __import__("pathlib").Path(__file__).resolve().parents[1]


def _flight(scenario, n, kernel, steps=60):
    """Lander 0's states and observations under an open-loop action sequence, flown in a batch of ``n``."""
    env = VectorLanderEnv(n, scenario, kernel=kernel)
    obs, _ = env.reset(seed=5)
    states, observations = [env.state[0].copy()], [obs[0].copy()]
    for t in range(steps):
        obs = env.step(np.tile(np.sin(np.arange(6) + 0.3 * t)[None], (n, 1)))[0]
        states.append(env.state[0].copy())
        observations.append(obs[0].copy())
    return np.stack(states), np.stack(observations)


@pytest.mark.parametrize("kernel", KERNELS)
@pytest.mark.parametrize("dispersed", [False, True], ids=["nominal", "dispersed"])
def test_a_landers_flight_does_not_depend_on_its_batch_size(paper, kernel, dispersed):
    scenario = dataclasses.replace(paper, dispersions=load_dispersions(ROOT / "experiments" / "dispersions" / "nominal.yaml")) if dispersed else paper
    s1, o1 = _flight(scenario, 1, kernel)
    for n in (3, 8, 37):
        s, o = _flight(scenario, n, kernel)
        np.testing.assert_allclose(s, s1, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(o, o1, rtol=1e-6, atol=1e-6)


@pytest.mark.skipif(not compiled.AVAILABLE, reason="needs numba")
def test_one_step_agrees_across_kernels_to_rounding(paper):
    envs = [VectorLanderEnv(16, paper, kernel=k) for k in ("python", "numba")]
    rng = np.random.default_rng(1)
    for e in envs:
        e.reset(seed=2)
    for _ in range(20):
        a = rng.uniform(-1, 1, (16, 6))
        start = envs[0].state.copy()
        envs[1].state[:] = start  # the same state into both: one step's difference only
        envs[1].time[:] = envs[0].time
        for e in envs:
            e.step(a)
        np.testing.assert_allclose(envs[1].state, envs[0].state, rtol=1e-12, atol=1e-9)


def test_the_kernel_is_a_config_value_and_the_env_says_which_ran(paper):
    from softland.config import ConfigError, from_dict
    from softland.scenario import ScenarioConfig

    env = VectorLanderEnv(2, dataclasses.replace(paper, sim=dataclasses.replace(paper.sim, kernel="python")))
    assert env.kernel == "python" and env.scenario.sim.kernel == "python"
    auto = VectorLanderEnv(2, paper)
    assert auto.kernel == auto.scenario.sim.kernel == resolve_kernel("auto") != "auto"
    with pytest.raises(ConfigError, match="sim.kernel"):
        from_dict(ScenarioConfig, {"sim": {"kernel": "fortran"}})


def test_evaluations_and_run_configs_record_the_kernel(tmp_path):
    from softland import evaluate
    from softland.config import read_yaml
    from softland.runconfig import from_mapping
    from softland.trainer import Trainer

    out = tmp_path / "eval.json"
    assert evaluate.main(["--controller", "baseline", "--episodes", "2", "--json", str(out)]) == 0
    assert json.loads(out.read_text())["kernel"] == resolve_kernel("auto")
    cfg = from_mapping({"algo": "sac", "agent": {"hidden": [8], "batch_size": 8},
                        "train": {"total_steps": 20, "warmup_steps": 10, "eval_every": 0, "checkpoint_every": 0},
                        "env": {"sim": {"kernel": "python"}}})
    Trainer(cfg, tmp_path / "run", progress=False).run()
    assert read_yaml(tmp_path / "run" / "config.yaml")["env"]["sim"]["kernel"] == "python"


# ----------------------------------------------------------------------------- caches
def test_keyed_records_refuse_other_inputs_implausible_results_and_survive_an_unwritable_directory(tmp_path):
    records = KeyedRecords(tmp_path, "demo", 1)
    inputs = {"seed": 3, "landers": (1, 2)}
    records_inputs = {"landers": [1, 2], "seed": 3}
    assert records.load(inputs) is None
    assert records.save(inputs, {"x": [1.0, 2.0]})
    assert records.load({"seed": 3, "landers": [1, 2]}) == {"x": [1.0, 2.0]}  # tuples and lists are the same data
    path = records.path(inputs)
    stored = json.loads(path.read_text())
    stored["inputs"]["seed"] = 4  # a record of other inputs under this name
    path.write_text(json.dumps(stored))
    with pytest.warns(UserWarning, match="other inputs"):
        assert records.load(inputs) is None
    records.save(inputs, {"x": [-1.0]})
    with pytest.warns(UserWarning, match="implausible: negative"):
        assert records.load(inputs, check=lambda r: "negative" if min(r["x"]) < 0 else None) is None
    records.save(inputs, {"y": 1.0})  # a result of another shape than the check reads: refused, not a traceback
    with pytest.warns(UserWarning, match="implausible: not of this record's shape"):
        assert records.load(inputs, check=lambda r: "negative" if min(r["x"]) < 0 else None) is None
    path.write_text(json.dumps({"kind": "demo", "version": 1, "inputs": records_inputs}))
    with pytest.warns(UserWarning, match="without a result"):
        assert records.load(inputs) is None
    assert KeyedRecords(tmp_path, "demo", 2).load(inputs) is None  # another version never answers
    blocked = tmp_path / "file"
    blocked.write_text("")
    with pytest.warns(UserWarning, match="could not keep"):
        assert KeyedRecords(blocked / "sub", "demo", 1).save(inputs, {"x": [1.0]}) is False


@pytest.mark.parametrize("damage", ["wrong length", "negated", "huge"])
def test_a_damaged_fuel_bound_cache_is_solved_again(tmp_path, paper, damage):
    pytest.importorskip("cvxpy")
    from softland.evaluate import fuel_bounds

    good = fuel_bounds(paper, 2, 11, tmp_path)
    (path,) = tmp_path.glob("*.json")
    stored = json.loads(path.read_text())
    b = stored["result"]["fuel_bound_kg"]
    stored["result"]["fuel_bound_kg"] = {"wrong length": b[:1], "negated": [-x for x in b], "huge": [1e300 for _ in b]}[damage]
    path.write_text(json.dumps(stored))
    with pytest.warns(UserWarning, match="implausible"):
        again = fuel_bounds(paper, 2, 11, tmp_path)
    np.testing.assert_allclose(again, good)


@pytest.mark.parametrize("damage", ["shifted 30 m", "another lander's plan", "reversed times"])
def test_a_plan_cache_file_of_the_wrong_content_is_solved_again(tmp_path, paper, damage):
    pytest.importorskip("cvxpy")
    from softland.optimal import PlanCache
    from softland.scenario import load_scenario

    precision = load_scenario(ROOT / "experiments" / "scenarios" / "precision.yaml")
    env = VectorLanderEnv(2, precision, plan_memo=PlanCache(tmp_path), kernel="python")
    env.reset(seed=4)
    good = env.lander.plan.position.copy()
    files = sorted(tmp_path.glob("*.json"))
    assert len(files) == 2
    records = [json.loads(f.read_text()) for f in files]
    for f, record, other in zip(files, records, records[::-1]):
        p = {k: np.array(v) for k, v in record["result"].items()}
        if damage == "shifted 30 m":
            p["position"] = p["position"] + np.array([30.0, 0.0, 0.0])
        elif damage == "another lander's plan":
            p = {k: np.array(v) for k, v in other["result"].items()}
        else:
            p["t"] = p["t"][::-1].copy()
        f.write_text(json.dumps({**record, "result": {k: v.tolist() for k, v in p.items()}}))
    again = VectorLanderEnv(2, precision, plan_memo=PlanCache(tmp_path), kernel="python")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        again.reset(seed=4)
    assert sum("implausible" in str(w.message) for w in caught) == 2
    np.testing.assert_allclose(again.lander.plan.position, good, atol=1e-6)


def test_a_robustness_cell_of_another_campaign_is_flown_again(tmp_path, capsys):
    from softland.robustness import main

    campaign = tmp_path / "c.yaml"
    campaign.write_text("wet_mass_pct: 5.0\n")
    args = ["--rows", "baseline", "--landers", "3", "--together", "3", "--results", str(tmp_path), "--campaign", str(campaign)]
    assert main(args) == 0
    capsys.readouterr()
    assert main(args) == 0
    assert "% of" not in capsys.readouterr().out  # the same campaign: every cell kept
    campaign.write_text("wet_mass_pct: 9.0\n")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert main(args) == 0
    flown = capsys.readouterr().out
    assert "baseline       wet_mass_pct" in flown and "together" in flown  # the cells the campaign changed are flown again
    cell = json.loads((tmp_path / "robustness" / "baseline__together__3.json").read_text())
    assert cell["result"]["dispersions"]["wet_mass_pct"] == 9.0 and cell["result"]["kernel"] == resolve_kernel("auto")


def test_a_record_made_before_a_scenario_key_existed_answers_while_the_key_keeps_its_default(tmp_path):
    """robustness cells and zoo cards compare their scenario with every key added since at its default."""
    import copy

    from softland.config import to_dict
    from softland.scenario import load_scenario, scenario_differences

    now = {"scenario": to_dict(load_scenario()), "landers": 3}
    old = json.loads(json.dumps(now))
    del old["scenario"]["observation"]["history"], old["scenario"]["lander"]["rcs"]  # keys added after such a record
    records = KeyedRecords(tmp_path, "cell", 1, scenario_differences)
    records.write(old, {"landed": 3}, name="r")
    assert records.load(now, name="r") == {"landed": 3}
    other = copy.deepcopy(now)
    other["scenario"]["observation"]["history"] = 2
    with pytest.warns(UserWarning, match="scenario differs"):
        assert records.load(other, name="r") is None
