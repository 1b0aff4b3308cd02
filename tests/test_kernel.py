"""The step (softland.env.kernel), compiled and interpreted, against its NumPy oracle (tests/oracle.py)."""

import dataclasses
import typing

import numpy as np
import pytest
from oracle import oracle_env

from softland.env import kernel as compiled
from softland.env.outcome import Outcome
from softland.env.reference import PlanReference
from softland.env.vector import VectorLanderEnv
from softland.scenario import EngineOutConfig, LimitsConfig, ObservationConfig, RcsConfig, ReferenceConfig, load_dispersions, load_scenario
from softland.sim.rotation import quat_from_euler

KERNELS = ["python"] + (["numba"] if compiled.AVAILABLE else [])


def test_the_reference_modes_are_the_configs():
    assert compiled.REFERENCE_MODES.keys() == set(typing.get_args(typing.get_type_hints(ReferenceConfig)["mode"]))


def _variants():
    paper = load_scenario()
    yield "paper", paper
    yield "constant-reference", dataclasses.replace(paper, reference=ReferenceConfig(mode="constant", velocity=(1.0, -2.0, -3.0)))
    yield "extras-substeps-yaw-fail", dataclasses.replace(
        paper, observation=ObservationConfig(position=True, position_scale=50.0, mass=True),
        sim=dataclasses.replace(paper.sim, substeps=3, timeout="fail"), limits=LimitsConfig(touchdown_yaw_deg=20.0),
        wind=dataclasses.replace(paper.wind, enabled=False))
    campaign = load_dispersions("experiments/dispersions/nominal.yaml")
    stuck = EngineOutConfig(probability=0.7, time=(0.0, 50.0), mode="stuck")
    yield "dispersed-stuck-delay", dataclasses.replace(paper, dispersions=dataclasses.replace(campaign, engine_out=stuck, delay_steps=1))
    # the yaw RCS (lander.rcs) on a dispersed lander: the couple, its flow from the same tank, the fuel limit on both
    yield "rcs-dispersed", dataclasses.replace(paper, lander=dataclasses.replace(paper.lander, rcs=RcsConfig(yaw_torque_nm=400.0)),
                                               dispersions=dataclasses.replace(campaign, engine_out=stuck))
    yield "dispersed-off-extras", dataclasses.replace(
        paper, dispersions=dataclasses.replace(campaign, engine_out=dataclasses.replace(stuck, mode="off")),
        observation=ObservationConfig(position=True, mass=True, stopping_speed=True))
    pytest.importorskip("cvxpy")
    yield "precision", load_scenario("experiments/scenarios/precision.yaml")
    precision = load_scenario("experiments/scenarios/precision.yaml")
    yield "precision-no-field", dataclasses.replace(precision, reference=dataclasses.replace(precision.reference, plan_position_gain=0.0))
    yield "precision-dispersed-field", dataclasses.replace(precision, dispersions=campaign,
                                                           reference=dataclasses.replace(precision.reference, plan_position_gain=0.4))


def _edge_states(env: VectorLanderEnv, rng: np.random.Generator) -> None:
    """Put the landers at the boundaries of every case the step distinguishes."""
    s, n = env.state, env.num_envs
    near_ground = rng.random(n) < 0.5
    s[near_ground, 2] = rng.uniform(-0.05, 0.4, near_ground.sum())  # touch down in this step, or just not
    s[near_ground, 3:6] = rng.uniform([-1.5, -1.5, -2.2], [1.5, 1.5, 0.5], (near_ground.sum(), 3))  # soft or hard
    s[:, 10:13] = rng.uniform(-0.3, 0.3, (n, 3))  # some rates over the touchdown limit
    tilt = rng.uniform(-35.0, 35.0, (n, 2))  # some beyond the crash attitude, some beyond the touchdown one
    upright = near_ground & (rng.random(n) < 0.5)  # candidates for a soft landing
    tilt[upright] /= 5.0
    s[upright, 10:13] /= 4.0
    tilt[:3] = [[0.0, 90.0], [0.0, -89.99], [10.0, 84.3]]  # gimbal lock and the switch to normalised pairs
    yaw = rng.uniform(-180.0, 180.0, n)
    yaw[::2] /= 6.0  # within a yaw limit of 30 degrees or so
    q = quat_from_euler(*np.deg2rad(tilt.T), np.deg2rad(yaw))
    s[:, 6:10] = q
    low = rng.random(n) < 0.2
    s[low, 13] = env.scenario.lander.dry_mass + rng.uniform(0.0, 2.0, low.sum())  # out of fuel in this step
    env.time[:] = rng.uniform(0.0, env.scenario.sim.t_final, n)
    env.time[rng.random(n) < 0.2] = env.scenario.sim.t_final - env.scenario.sim.dt  # time out in this step


@pytest.mark.parametrize("kernel", KERNELS)
@pytest.mark.parametrize("name,scenario", list(_variants()), ids=lambda v: v if isinstance(v, str) else "")
def test_one_step_agrees_with_the_numpy_oracle(name, scenario, kernel):
    n = 200
    ref, fast = oracle_env(n, scenario, kernel=kernel), VectorLanderEnv(n, scenario, kernel=kernel)
    optimal = scenario.reference.mode == "optimal"
    if optimal:  # no solves: the plans below are made up, and the resets fly the straight descent
        ref.retire(np.ones(n, dtype=bool))
        fast.retire(np.ones(n, dtype=bool))
    ref.reset(seed=11)
    rng = np.random.default_rng(5)
    seen = set()
    for _ in range(4):
        _edge_states(ref, rng)
        if optimal:  # a plan of 41 nodes per lander, ended for some, absent (0 s) for others
            final_time = np.where(rng.random(n) < 0.1, 0.0, rng.uniform(2.0, 40.0, n))
            ref.lander = ref.lander._replace(plan=PlanReference(final_time, *(rng.normal(0.0, 50.0, (n, 41, 3)) for _ in range(3))))
        fast.load_state_dict(ref.state_dict())
        action = rng.uniform(-1.3, 1.3, (n, ref.act_dim))  # clipped by both
        a, b = ref.step(action), fast.step(action)
        np.testing.assert_array_equal(a[2], b[2])
        np.testing.assert_array_equal(a[3], b[3])
        np.testing.assert_array_equal(a[4]["outcome"], b[4]["outcome"])
        seen |= set(a[4]["outcome"].tolist())
        # the same states after the step and the autoreset (the float32 wind sine differs in its last bit)
        np.testing.assert_allclose(b[0], a[0], rtol=1e-5, atol=1e-6)
        np.testing.assert_allclose(fast.state, ref.state, rtol=1e-12, atol=1e-8)
        np.testing.assert_allclose(b[1], a[1], rtol=1e-9, atol=1e-8)
        for k in a[4]["reward_terms"]:
            np.testing.assert_allclose(b[4]["reward_terms"][k], a[4]["reward_terms"][k], rtol=1e-9, atol=1e-8, err_msg=k)
        for k in ("thrust", "mass_rate", "final_obs", "final_state", "landing_error", "touchdown_speed", "fuel_used", "flight_time"):
            np.testing.assert_allclose(b[4][k], a[4][k], rtol=1e-6, atol=1e-6, err_msg=k)
    expected = {int(o) for o in Outcome}
    assert seen == expected, f"{name}: the edge states reached only {sorted(seen)}"


def test_a_landing_flown_by_the_baseline_agrees_with_the_numpy_oracle(paper):
    from softland.control.baseline import BaselineController

    results = []
    for env in [oracle_env(16, paper)] + [VectorLanderEnv(16, paper, kernel=k) for k in KERNELS]:
        policy = BaselineController(env)
        obs, info = env.reset(seed=2021)
        done, final = np.zeros(16, dtype=bool), {}
        while not done.all():
            obs, _, term, trunc, info = env.step(policy(obs, info["truth"]))
            new = (term | trunc) & ~done
            for k in ("landing_error", "fuel_used", "flight_time"):
                final.setdefault(k, np.zeros(16))[new] = info[k][new] if new.any() else 0
            final.setdefault("outcome", np.zeros(16, dtype=int))[new] = info["outcome"][new] if new.any() else 0
            done |= new
        results.append(final)
    a = results[0]
    assert (a["outcome"] == Outcome.LANDED).sum() >= 14
    for b in results[1:]:
        np.testing.assert_array_equal(a["outcome"], b["outcome"])
        for k in ("landing_error", "fuel_used", "flight_time"):
            np.testing.assert_allclose(b[k], a[k], rtol=1e-6, atol=1e-6, err_msg=k)


@pytest.mark.parametrize("kernel", KERNELS)
def test_bad_actions_are_refused_by_name_and_change_nothing(paper, kernel):
    env = VectorLanderEnv(3, paper, kernel=kernel)
    env.reset(seed=0)
    before = env.state_dict()
    action = np.zeros((3, 6))
    action[1, 4] = np.nan
    with pytest.raises(ValueError, match=r"lander 1, thruster 4"):
        env.step(action)
    with pytest.raises(ValueError, match=r"shape \(3, 6\)"):
        env.step(np.zeros((3, 5)))
    np.testing.assert_array_equal(env.state, before["state"])
    np.testing.assert_array_equal(env.time, before["time"])


def test_numba_kernel_is_refused_without_numba(monkeypatch, paper):
    monkeypatch.setattr(compiled, "AVAILABLE", False)
    with pytest.raises(ValueError, match=r"pip install 'softland-rl\[fast\]'"):
        VectorLanderEnv(1, paper, kernel="numba")
    assert VectorLanderEnv(1, paper).kernel == "python"
    with pytest.raises(ValueError, match="sim.kernel: must be"):
        VectorLanderEnv(1, paper, kernel="c")
    with pytest.raises(ValueError, match="the NumPy step is the tests' oracle now"):
        VectorLanderEnv(1, paper, kernel="numpy")
