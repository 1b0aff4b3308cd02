"""The guidance a lander switches to once a thruster is out (softland.control.recovery), the
failure state run_episodes records, and the robustness table's landable and recovery columns."""

import dataclasses
import math

import numpy as np
import pytest

pytest.importorskip("cvxpy")

from softland.control.attitude import ThrustVectorControl  # noqa: E402
from softland.control.baseline import BaselineController  # noqa: E402
from softland.control.engine_out import balanced_thrust_range  # noqa: E402
from softland.control.recovery import EngineOutRecovery, WithRecovery  # noqa: E402
from softland.env.dispersions import thruster_out  # noqa: E402
from softland.env.vector import Outcome, VectorLanderEnv  # noqa: E402
from softland.evaluate import run_episodes  # noqa: E402
from softland.scenario import DispersionConfig, EngineOutConfig  # noqa: E402


def failing(paper, time=(0.0, 0.0)):
    return dataclasses.replace(paper, dispersions=DispersionConfig(engine_out=EngineOutConfig(probability=1.0, time=time)))


def test_the_recovery_brakes_upright_or_tilts_by_hand(paper):
    """Two landers with thruster 0 out: one fast and low brakes upright at (w^2 - v_td^2) / 2h;
    one slow and high, which the band's floor would stop above the ground, tilts the floor's force by 24 deg."""
    env = VectorLanderEnv(2, failing(paper))
    env.reset(seed=0)
    env.dispersed.failed[:] = 0
    s = env.state
    s[:, 0:6] = [[0.0, 0.0, 100.0, 0.0, 0.0, -20.0], [0.0, 0.0, 300.0, 0.0, 0.0, -5.0]]
    recovery = EngineOutRecovery(env, ThrustVectorControl(env))
    force = recovery.override(np.zeros((2, 3)))
    m, g = s[:, 13], paper.world.gravity
    np.testing.assert_allclose(force[0], [0.0, 0.0, m[0] * (g + (20.0**2 - 1.0) / 200.0)], rtol=1e-12)
    floor = balanced_thrust_range(paper.lander, 0)[0]
    tilt = math.radians(24.0)
    np.testing.assert_allclose(force[1], [floor * math.sin(tilt), 0.0, floor * math.cos(tilt)], rtol=1e-9)
    # the heading is held, and reverses once the horizontal velocity along it passes 10 m/s
    s[1, 3] = 9.0
    assert recovery.override(np.zeros((2, 3)))[1, 0] > 0
    s[1, 3] = 11.0
    assert recovery.override(np.zeros((2, 3)))[1, 0] < 0


def test_the_recovery_needs_an_engine_out_scenario(paper):
    env = VectorLanderEnv(2, paper)
    with pytest.raises(ValueError, match="engine_out.probability"):
        EngineOutRecovery(env, ThrustVectorControl(env))


def test_a_policy_flies_until_its_thruster_is_out_and_the_recovery_after(paper):
    env = VectorLanderEnv(6, failing(paper, (1.0, 3.0)))
    obs, _ = env.reset(seed=4)
    policy = WithRecovery(env, lambda o: np.full((len(o), 6), 0.25))
    handed = np.zeros(6, dtype=bool)
    for _ in range(20):
        out = thruster_out(env.dispersed, env.time)
        action = policy(obs)
        np.testing.assert_array_equal(action[~out], 0.25)
        assert (action[out] != 0.25).any(axis=1).all()
        handed |= out
        obs, *_ = env.step(action)
    assert handed.all()


def test_the_baseline_told_of_an_early_failure_lands_every_lander(paper):
    """Early failures (first 5 s, high and fast): the balanced band brakes upright, and the baseline
    with its recovery lands all of them."""
    results = run_episodes(failing(paper, (0.0, 5.0)), BaselineController, 24, 11)
    assert (results["outcome"] == Outcome.LANDED).all()


def test_run_episodes_records_the_state_the_thruster_goes_out_in(paper):
    scenario = failing(paper, (2.0, 6.0))
    results = run_episodes(scenario, BaselineController, 5, 3, kernel="numpy")
    env = VectorLanderEnv(5, scenario, kernel="numpy")
    obs, _ = env.reset(seed=3)
    policy, seen = BaselineController(env), np.zeros(5, dtype=bool)
    for _ in range(40):
        now = thruster_out(env.dispersed, env.time) & ~seen
        np.testing.assert_array_equal(results["failure_state"][now], env.state[now])
        seen |= now
        obs, *_ = env.step(policy(obs))
    assert seen.all()
    np.testing.assert_array_less(results["fail_time"], 6.0 + 1e-9)


def test_the_landable_record_is_a_subset_of_the_failures_in_flight(tmp_path, paper):
    from softland.robustness import fly_cell

    engine_out = dataclasses.replace(DispersionConfig(), engine_out=EngineOutConfig(probability=1.0, time=(0.0, 45.0)))
    cell = fly_cell("baseline", "engine_out", engine_out, 60, tmp_path, paper)
    flying, landable = (np.array([c == "1" for c in cell[k]]) for k in ("in_flight", "landable"))
    assert landable.any() and (flying & ~landable).any()  # some failures are landable, some (slow, low, late) not
    assert not (landable & ~flying).any()
    landed = np.array([int(o) for o in cell["outcome"]]) == Outcome.LANDED
    assert landed[landable].mean() >= 0.9  # the recovery lands what the envelope says can land
