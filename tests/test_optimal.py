"""The convex fuel bound: validated against the 1-D bang-bang closed form, converged in the
node count, never beaten by what the 6-DOF simulator flies; --fuel-bound and --controller lcvx."""

import json
import math

import numpy as np
import pytest

pytest.importorskip("cvxpy")
pytest.importorskip("clarabel")

from softland import evaluate  # noqa: E402
from softland.env.vector import VectorLanderEnv  # noqa: E402
from softland.evaluate import fuel_bounds  # noqa: E402
from softland.optimal import FuelOptimalDescent, PointMassLander, fuel_bound_problem  # noqa: E402
from softland.scenario import load_scenario  # noqa: E402


def _arc(h, v, m, thrust, tau, lander, vertical=1.0):
    """Closed-form vertical flight for tau seconds at constant thrust, ``vertical`` of it upward
    (the rocket equation)."""
    k = lander.alpha * thrust / m
    log = math.log(1.0 - k * tau)
    v_end = v - lander.gravity * tau - vertical * log / lander.alpha
    h_end = h + v * tau - lander.gravity * tau**2 / 2 + vertical * ((1 - k * tau) * log + k * tau) / (lander.alpha * k)
    return h_end, v_end, m - lander.alpha * thrust * tau


def _bisect(f, lo, hi, iters=200):
    for _ in range(iters):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if f(mid) > 0 else (lo, mid)
    return (lo + hi) / 2


def _brake(h0, v0, m0, lander, s, coast_vertical=1.0):
    """Coast s seconds at the least thrust, then full thrust until at rest: (height then, braking time)."""
    h, v, m = _arc(h0, v0, m0, lander.rho1, s, lander, coast_vertical)
    tau = _bisect(lambda t: -_arc(h, v, m, lander.rho2, t, lander)[1], 0.0, 0.99 * m / (lander.alpha * lander.rho2))
    return _arc(h, v, m, lander.rho2, tau, lander)[0], tau


def _bang_bang(h0, v0, m0, lander, coast_vertical=1.0):
    """Least-thrust coast (``coast_vertical`` of it upward), then full thrust to rest at h = 0:
    the 1-D fuel optimum; (fuel, t_f)."""
    s = _bisect(lambda s: _brake(h0, v0, m0, lander, s, coast_vertical)[0], 0.0, 30.0)
    tau = _brake(h0, v0, m0, lander, s, coast_vertical)[1]
    return lander.alpha * (lander.rho1 * s + lander.rho2 * tau), s + tau


def test_the_vertical_case_matches_the_bang_bang_closed_form():
    """Straight down with the thrust held vertical, the optimum coasts at the least thrust and
    brakes at full thrust. (Allowed to tilt, the relaxation may also spend thrust off the vertical,
    ‖u‖ < sigma, which a lander realises by rocking: its bound is then lower than this one.)"""
    lander = PointMassLander.from_scenario(load_scenario())
    cos_tilt = 1.0
    fuel, t_f = _bang_bang(300.0, -20.0, 1700.0, lander, cos_tilt)
    tilted = FuelOptimalDescent(lander, nodes=80, max_tilt_deg=30.0).solve_free_time((0.0, 0.0, 300.0), (0.0, 0.0, -20.0), 1700.0)
    assert tilted.fuel < fuel
    plan = FuelOptimalDescent(lander, nodes=80, max_tilt_deg=0.0).solve_free_time((0.0, 0.0, 300.0), (0.0, 0.0, -20.0), 1700.0)
    assert plan.fuel == pytest.approx(fuel, rel=5e-3), (plan.fuel, fuel)
    assert plan.final_time == pytest.approx(t_f, rel=2e-2)
    np.testing.assert_allclose(plan.position[-1], 0.0, atol=1e-4)
    np.testing.assert_allclose(plan.velocity[-1], 0.0, atol=1e-4)
    thrust = plan.acceleration[:, 2] * plan.mass  # vertical thrust: least, then full
    assert thrust[0] == pytest.approx(lander.rho1 * cos_tilt, rel=1e-2) and thrust[-1] == pytest.approx(lander.rho2, rel=1e-2)


def test_the_bound_converges_as_the_node_count_grows():
    scenario = load_scenario()
    env = VectorLanderEnv(1, scenario)
    env.reset(seed=3)
    s = env.state[0]
    fuel = [fuel_bound_problem(scenario, n).solve(s[0:3], s[3:6], s[13], 15.0).fuel for n in (10, 20, 40, 80)]
    gap = np.abs(np.array(fuel[:3]) - fuel[3]) / fuel[3]  # against 80 nodes
    assert gap[0] > gap[2] and gap[1] > gap[2] * 0.5, fuel
    assert gap[2] < 2e-4, fuel  # 40 nodes (the bound's) are within 0.02% of 80


def test_no_flown_landing_beats_its_bound(tmp_path):
    scenario = load_scenario()
    bounds = fuel_bounds(scenario, 6, 31337, cache_dir=tmp_path)
    assert np.isfinite(bounds).all() and (50 < bounds).all() and (bounds < 90).all()
    for make_policy in (evaluate.baseline_policy, evaluate.lcvx_policy):
        res = evaluate.run_episodes(scenario, make_policy, 6, 31337)
        landed = res["outcome"] == 1
        assert landed.sum() >= 5
        assert (res["fuel_used"][landed] >= bounds[landed] * 0.99).all(), (res["fuel_used"], bounds)


def test_no_learned_landing_beats_its_bound(tmp_path):
    """The committed RL policies nearest the optimum (the precision rows) and a tuned row stay
    above each lander's bound too (the bound is of the initial state, whatever the task)."""
    from pathlib import Path

    from softland.policy import load_policy

    root = Path(__file__).resolve().parents[1] / "results" / "policies"
    for name in ("sac-precision_seed1", "sac-tuned_seed0"):
        policy = load_policy(root / f"{name}.pt")
        bounds = fuel_bounds(policy.scenario, 8, 31337, cache_dir=tmp_path)
        res = evaluate.run_episodes(policy.scenario, lambda env, p=policy: p, 8, 31337)
        landed = res["outcome"] == 1
        assert landed.sum() >= 6, (name, res["outcome"])
        assert (res["fuel_used"][landed] >= bounds[landed] * 0.99).all(), (name, res["fuel_used"], bounds)


def test_lcvx_lands_on_the_target_near_the_optimum(tmp_path):
    scenario = load_scenario()
    res = evaluate.run_episodes(scenario, evaluate.lcvx_policy, 4, 31337)
    res["fuel_bound"] = fuel_bounds(scenario, 4, 31337, cache_dir=tmp_path)
    rep = evaluate.summarize_landings(res)
    assert rep["outcomes"]["landed"] == 4
    assert rep["landing_error_m"]["median"] < 2.0
    assert rep["fuel_ratio"]["median"] < 1.3  # the baseline's is ~2.3


def test_evaluate_fuel_bound_writes_every_lander_and_reuses_the_cache(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("SOFTLAND_CACHE", str(tmp_path / "cache"))
    out = tmp_path / "rep.json"
    args = ["--controller", "baseline", "--episodes", "3", "--seed", "7", "--fuel-bound", "--json", str(out)]
    assert evaluate.main(args) == 0
    assert "fuel / bound (landed)" in capsys.readouterr().out
    rep = json.loads(out.read_text())
    assert len(rep["per_episode"]) == 3
    keys = {"initial_position", "initial_velocity", "initial_mass", "outcome", "fuel_used_kg", "landing_error_m",
            "touchdown_speed_mps", "fuel_bound_kg"}
    assert keys <= set(rep["per_episode"][0])
    ratios = [e["fuel_used_kg"] / e["fuel_bound_kg"] for e in rep["per_episode"]]
    assert rep["fuel_ratio"]["median"] == pytest.approx(float(np.median(ratios)))
    assert min(ratios) > 1.5  # the Eq. 31 baseline burns about twice the optimum
    # a second report does not solve again
    monkeypatch.setattr(FuelOptimalDescent, "solve", lambda *a, **k: pytest.fail("solved twice"))
    assert evaluate.main(args) == 0
    assert json.loads(out.read_text())["per_episode"] == rep["per_episode"]


def test_a_second_study_of_the_same_landers_takes_its_bounds_and_optima_from_the_users_cache(tmp_path, monkeypatch):
    """A study keeps its bounds in its own ``bounds/`` and in the user's cache; another study of the
    same landers solves nothing and keeps them in its own directory too. The optimum tracks that the
    report draws are the bound's optima: they start where the landers start, and their propellant is the bound."""
    monkeypatch.setenv("SOFTLAND_CACHE", str(tmp_path / "cache"))
    scenario = load_scenario()
    bounds = fuel_bounds(scenario, 3, 5, tmp_path / "one")
    tracks = evaluate.optimum_tracks(scenario, 3, 5, 2, tmp_path / "one")
    env = VectorLanderEnv(3, scenario)
    env.reset(seed=5)
    problem = fuel_bound_problem(scenario, evaluate.BOUND_NODES)
    for j, track in enumerate(tracks):
        np.testing.assert_allclose(track[0], env.state[j, 0:3])
        np.testing.assert_allclose(track[-1], 0.0, atol=1e-6)
        assert problem.solve_free_time(env.state[j, 0:3], env.state[j, 3:6], env.state[j, 13], (2.0, scenario.sim.t_final)).fuel \
            == pytest.approx(bounds[j], rel=1e-6)
    monkeypatch.setattr(FuelOptimalDescent, "solve", lambda *a, **k: pytest.fail("solved twice"))
    np.testing.assert_array_equal(fuel_bounds(scenario, 3, 5, tmp_path / "two"), bounds)
    assert all(np.array_equal(a, b) for a, b in zip(evaluate.optimum_tracks(scenario, 3, 5, 2, tmp_path / "two"), tracks))
    assert len(list((tmp_path / "two").glob("*.json"))) == 2  # kept beside the second study's results as well
    for path in (tmp_path / "two").glob("*.json"):  # a track moved 30 m is not the optimum of its lander: never drawn
        stored = json.loads(path.read_text())
        if stored["kind"] == "optimum-tracks":
            stored["result"]["position_m"][1] = (np.asarray(stored["result"]["position_m"][1]) + 30.0).tolist()
            path.write_text(json.dumps(stored))
    with pytest.warns(UserWarning, match="lander 1's track is not"):
        again = evaluate.optimum_tracks(scenario, 3, 5, 2, tmp_path / "two")
    assert all(np.array_equal(a, b) for a, b in zip(again, tracks))  # the user's cache still holds the right ones


def test_a_glide_slope_keeps_the_plan_in_its_cone_and_costs_fuel():
    lander = PointMassLander.from_scenario(load_scenario())
    start = ((90.0, -40.0, 280.0), (-3.0, 1.0, -20.0), 1700.0)
    free = FuelOptimalDescent(lander, nodes=30).solve(*start, 16.0)
    cone = FuelOptimalDescent(lander, nodes=30, glide_slope_deg=70.0).solve(*start, 16.0)
    r = cone.position
    assert (np.hypot(r[:, 0], r[:, 1]) * math.tan(math.radians(70.0)) <= r[:, 2] + 1e-5).all()
    r = free.position
    assert not (np.hypot(r[:, 0], r[:, 1]) * math.tan(math.radians(70.0)) <= r[:, 2] + 1e-5).all()  # the cone binds
    assert cone.fuel >= free.fuel - 1e-6


def test_the_precision_plan_keeps_its_thrust_margins_and_a_bad_margin_is_refused():
    from softland.config import ConfigError, from_dict
    from softland.optimal import PlanSettings, flight_plan_problem
    from softland.scenario import ScenarioConfig

    scenario = load_scenario()
    full = PointMassLander.from_scenario(scenario)
    start = ((60.0, -30.0, 300.0), (2.0, 1.0, -25.0), 1700.0)
    thrust = {}
    for upper in (0.12, 0.3):
        plan = flight_plan_problem(scenario, PlanSettings(thrust_margin=(0.12, upper))).solve_free_time(*start, (2.0, 50.0))
        thrust[upper] = np.linalg.norm(plan.acceleration, axis=1) * plan.mass
        assert thrust[upper].max() <= full.rho2 * (1 - upper) * (1 + 1e-4)
        assert thrust[upper].min() >= full.rho1 * 1.12 * (1 - 1e-4)
    assert thrust[0.12].max() > full.rho2 * 0.7 * 1.01  # the wider margin binds
    with pytest.raises(ConfigError, match="plan_thrust_margin"):
        from_dict(ScenarioConfig, {"reference": {"plan_thrust_margin": [0.1, 0.6]}})


def test_the_plan_error_is_observed_at_its_own_scale():
    import dataclasses

    from softland.scenario import SCENARIO_DIR

    precision = load_scenario(SCENARIO_DIR / "precision.yaml")
    obs = {}
    for scale in (100.0, 10.0):
        scenario = dataclasses.replace(precision, observation=dataclasses.replace(precision.observation, plan_error_scale=scale))
        env = VectorLanderEnv(2, scenario)
        env.reset(seed=3)
        obs[scale] = env.step(np.zeros((2, 6)))[0]
    k = 16 + 3 + 1  # Eq. (38), the position, the fuel: then r - r_ref
    assert np.abs(obs[100.0][:, k:k + 3]).max() > 0
    np.testing.assert_allclose(obs[10.0][:, k:k + 3], 10 * obs[100.0][:, k:k + 3], rtol=1e-5)
    np.testing.assert_array_equal(obs[10.0][:, :k], obs[100.0][:, :k])


def test_a_plan_memo_gives_the_same_plans_without_solving_again(monkeypatch):
    from softland.scenario import SCENARIO_DIR

    scenario, memo = load_scenario(SCENARIO_DIR / "precision.yaml"), {}
    first = VectorLanderEnv(2, scenario, plan_memo=memo)
    first.reset(seed=5)
    assert len(memo) == 2
    second = VectorLanderEnv(2, scenario, plan_memo=memo)
    monkeypatch.setattr(second.planner.problem, "solve_free_time", lambda *a, **k: pytest.fail("solved again"))
    second.reset(seed=5)
    for a, b in zip(first.lander.plan, second.lander.plan):
        np.testing.assert_array_equal(a, b)


def test_a_plan_memo_serves_every_campaign_that_keeps_the_initial_state(monkeypatch):
    """A plan depends on the nominal lander and the initial state: landers flown nominally lend
    their plans to the same landers under a campaign that leaves the initial state alone, or
    observed and rewarded otherwise, while a wet-mass dispersion (a different initial mass) or
    another thrust margin solves plans of its own."""
    import dataclasses

    from softland.scenario import SCENARIO_DIR, DispersionConfig

    scenario, memo = load_scenario(SCENARIO_DIR / "precision.yaml"), {}
    nominal = VectorLanderEnv(2, scenario, plan_memo=memo)
    nominal.reset(seed=5)
    remembering = dataclasses.replace(scenario, observation=dataclasses.replace(scenario.observation, previous_action=True),
                                      reward=dataclasses.replace(scenario.reward, landing_error=-1.0))
    for other in (dataclasses.replace(scenario, dispersions=DispersionConfig(misalignment_deg=0.5)), remembering):
        env = VectorLanderEnv(2, other, plan_memo=memo)
        with monkeypatch.context() as m:
            m.setattr(env.planner.problem, "solve_free_time", lambda *a, **k: pytest.fail("solved again"))
            env.reset(seed=5)
        for a, b in zip(nominal.lander.plan, env.lander.plan):
            np.testing.assert_array_equal(a, b)
    heavier = VectorLanderEnv(2, dataclasses.replace(scenario, dispersions=DispersionConfig(wet_mass_pct=5.0)), plan_memo=memo)
    heavier.reset(seed=5)
    assert len(memo) == 4 and not np.array_equal(heavier.lander.plan.position, nominal.lander.plan.position)
    tighter = VectorLanderEnv(2, dataclasses.replace(scenario, reference=dataclasses.replace(scenario.reference, plan_thrust_margin=(0.12, 0.3))),
                              plan_memo=memo)
    tighter.reset(seed=5)
    assert len(memo) == 6


def test_a_plan_cache_on_disk_serves_another_process_the_same_plans(monkeypatch, tmp_path):
    """What one robustness run solved, the next (a new process, a new cache object over the same
    directory) reads back exactly, without solving; files are data (JSON beside their inputs)."""
    from softland.optimal import PlanCache
    from softland.scenario import SCENARIO_DIR

    scenario = load_scenario(SCENARIO_DIR / "precision.yaml")
    first = VectorLanderEnv(2, scenario, plan_memo=PlanCache(tmp_path))
    first.reset(seed=5)
    files = sorted(tmp_path.glob("*.json"))
    assert len(files) == 2
    second = VectorLanderEnv(2, scenario, plan_memo=PlanCache(tmp_path))
    monkeypatch.setattr(second.planner.problem, "solve_free_time", lambda *a, **k: pytest.fail("solved again"))
    second.reset(seed=5)
    for a, b in zip(first.lander.plan, second.lander.plan):
        np.testing.assert_array_equal(a, b)
    good = json.loads(files[0].read_text())
    not_a_plan = json.dumps({**good, "result": {**good["result"], "t": "soon"}}).encode()
    for content in (b"", b"not a plan", files[0].read_bytes()[:100], not_a_plan):  # never trusted: solved again
        for f in files:
            f.write_bytes(content)
        third = VectorLanderEnv(2, scenario, plan_memo=PlanCache(tmp_path))
        with pytest.warns(UserWarning, match="ignoring"):
            third.reset(seed=5)
        for a, b in zip(first.lander.plan, third.lander.plan):
            np.testing.assert_array_equal(a, b)


def test_an_evaluation_solves_one_plan_per_lander(monkeypatch):
    """Each lander of run_episodes flies one episode: the autoreset after it solves no plan."""
    from softland.evaluate import run_episodes
    from softland.optimal import FuelOptimalDescent
    from softland.scenario import SCENARIO_DIR

    solve, calls = FuelOptimalDescent.solve_free_time, []
    monkeypatch.setattr(FuelOptimalDescent, "solve_free_time", lambda *a, **k: calls.append(1) or solve(*a, **k))
    run_episodes(load_scenario(SCENARIO_DIR / "precision.yaml"), lambda env: lambda obs: np.zeros((obs.shape[0], 6)), 3, 7)
    assert len(calls) == 3  # every lander ends, and autoresets, within the run


def test_the_lander_task_solves_its_evaluation_landers_plans_once_a_run(monkeypatch):
    """In-training evaluations fly the same landers every time: the second solves no plan and
    reports the same landings."""
    from softland.optimal import FuelOptimalDescent
    from softland.scenario import SCENARIO_DIR
    from softland.tasks import LanderTask

    task = LanderTask(load_scenario(SCENARIO_DIR / "precision.yaml"))
    policy = lambda obs: np.zeros((obs.shape[0], 6), dtype=np.float32)  # noqa: E731
    first = task.evaluate(policy, 3, 7)
    assert len(task.plan_memo) >= 3
    monkeypatch.setattr(FuelOptimalDescent, "solve_free_time", lambda *a, **k: pytest.fail("solved again"))
    second = task.evaluate(policy, 3, 7)
    assert first.report == second.report


def test_the_plan_position_gain_turns_v_ref_back_towards_the_plan_horizontally():
    """reference.plan_position_gain k: v_ref = v_plan - k (r - r_plan) in x and y, the plan's v_z
    kept; the observation's dv_b (Eq. 37) and the velocity reward see that v_ref."""
    import dataclasses

    from oracle import plan_reference

    from softland.config import ConfigError, from_dict
    from softland.scenario import SCENARIO_DIR, ReferenceConfig, ScenarioConfig
    from softland.sim.rotation import dcm_earth_to_body

    precision = load_scenario(SCENARIO_DIR / "precision.yaml")
    base = dataclasses.replace(precision, reference=dataclasses.replace(precision.reference, plan_position_gain=0.0))
    with pytest.raises(ConfigError, match="plan_position_gain"):
        from_dict(ScenarioConfig, {"reference": {"mode": "optimal", "plan_position_gain": -1.0}})
    with pytest.raises(ConfigError, match="plan_position_gain.*needs reference.mode: optimal"):
        from_dict(ScenarioConfig, {"reference": {"plan_position_gain": 0.2}})
    field = dataclasses.replace(base, reference=dataclasses.replace(base.reference, plan_position_gain=0.5))
    env = VectorLanderEnv(3, field)
    env.reset(seed=2)
    env.state[:, 0:3] += [[4.0, -2.0, 7.0], [0.0, 0.0, 0.0], [-1.0, 3.0, -5.0]]  # off the plan
    r_ref, v_plan, _ = plan_reference(env.lander.plan, env.time, env.plans.descent, env.params.gravity)
    c_eb = dcm_earth_to_body(env.state[:, 6:10])

    def v_err(e):  # v - v_ref, from the step's dv_b = C_e^b (v - v_ref)
        return np.einsum("nji,nj->ni", c_eb, e.observe()[:, 0:3].astype(np.float64))

    want = v_plan.copy()
    want[:, 0:2] -= 0.5 * (env.state[:, 0:2] - r_ref[:, 0:2])
    np.testing.assert_allclose(v_err(env), env.state[:, 3:6] - want, atol=1e-4)
    plain = VectorLanderEnv(3, base)
    plain.load_state_dict(env.state_dict())
    np.testing.assert_allclose(v_err(plain), env.state[:, 3:6] - v_plan, atol=1e-4)
    assert ReferenceConfig().plan_position_gain == 0.0
