"""The guidance a lander switches to once a thruster is out (softland.control.recovery), the
failure state run_episodes records, and the robustness table's landable and recovery columns."""

import dataclasses
import math

import numpy as np
import pytest

pytest.importorskip("cvxpy")

from softland.analysis.engine_out import balanced_thrust_range  # noqa: E402
from softland.control.attitude import ThrustVectorControl  # noqa: E402
from softland.control.baseline import BaselineController  # noqa: E402
from softland.control.recovery import EngineOutRecovery, WithRecovery, recovering  # noqa: E402
from softland.env.outcome import Outcome  # noqa: E402
from softland.env.truth import truth_now  # noqa: E402
from softland.env.vector import VectorLanderEnv  # noqa: E402
from softland.evaluate import run_episodes  # noqa: E402
from softland.scenario import DispersionConfig, EngineOutConfig  # noqa: E402


def failing(paper, time=(0.0, 0.0)):
    return dataclasses.replace(paper, dispersions=DispersionConfig(engine_out=EngineOutConfig(probability=1.0, time=time)))


def test_the_recovery_brakes_upright_or_tilts_by_hand(paper):
    """Two landers with thruster 0 out: one fast and low brakes upright at (w^2 - v_td^2) / 2h;
    one slow and high, which the band's floor would stop above the ground, tilts the floor's force by 24 deg."""
    env = VectorLanderEnv(2, failing(paper))
    truth = env.reset(seed=0)[1]["truth"]
    truth.dispersed.failed[:] = 0
    truth = truth_now(truth.state.copy(), truth.time, np.zeros(2, dtype=bool), truth.dispersed)  # a lander of our making
    s = truth.state
    s[:, 0:6] = [[0.0, 0.0, 100.0, 0.0, 0.0, -20.0], [0.0, 0.0, 300.0, 0.0, 0.0, -5.0]]
    recovery = EngineOutRecovery(env, ThrustVectorControl(env, told_of_failures=True))
    force = recovery.override(np.zeros((2, 3)), truth)
    m, g = s[:, 13], paper.world.gravity
    np.testing.assert_allclose(force[0], [0.0, 0.0, m[0] * (g + (20.0**2 - 1.0) / 200.0)], rtol=1e-12)
    floor = balanced_thrust_range(paper.lander, 0)[0]
    tilt = math.radians(24.0)
    np.testing.assert_allclose(force[1], [floor * math.sin(tilt), 0.0, floor * math.cos(tilt)], rtol=1e-9)
    # the heading is held, and reverses once the horizontal velocity along it passes 10 m/s
    s[1, 3] = 9.0
    assert recovery.override(np.zeros((2, 3)), truth)[1, 0] > 0
    s[1, 3] = 11.0
    assert recovery.override(np.zeros((2, 3)), truth)[1, 0] < 0


def test_the_recovery_needs_an_engine_out_scenario_with_the_thruster_off(paper):
    env = VectorLanderEnv(2, paper)
    with pytest.raises(ValueError, match="engine_out.probability"):
        EngineOutRecovery(env, ThrustVectorControl(env, told_of_failures=True))
    stuck = dataclasses.replace(paper, dispersions=DispersionConfig(engine_out=EngineOutConfig(probability=1.0, mode="stuck")))
    env = VectorLanderEnv(2, stuck)
    with pytest.raises(ValueError, match="mode 'off'"):  # a stuck thruster still gives thrust: the band does not hold
        EngineOutRecovery(env, ThrustVectorControl(env, told_of_failures=True))
    with pytest.raises(ValueError, match="told_of_failures"):
        EngineOutRecovery(VectorLanderEnv(2, failing(paper)), ThrustVectorControl(env))


def test_a_policy_flies_until_its_thruster_is_out_and_the_recovery_after(paper):
    env = VectorLanderEnv(6, failing(paper, (1.0, 3.0)))
    policy = WithRecovery(env, lambda o: np.full((len(o), 6), 0.25))
    hover = np.zeros((6, 3))
    obs, info = env.reset(seed=4)
    handed = np.zeros(6, dtype=bool)
    for _ in range(20):
        truth = info["truth"]
        out = truth.thruster_out
        np.testing.assert_array_equal(out, truth.time >= truth.dispersed.fail_time)
        action = policy(obs, truth)
        np.testing.assert_array_equal(action[~out], 0.25)
        hover[:, 2] = truth.state[:, 13] * paper.world.gravity
        np.testing.assert_array_equal(action[out], policy.attitude(policy.recovery.override(hover, truth), truth)[out])  # the recovery's
        handed |= out
        obs, _, _, _, info = env.step(action)
    assert handed.all()


def test_a_new_episode_forgets_the_last_ones_tilt_heading(paper):
    """A lander below the braking curve tilts in a heading it holds; when a new episode starts it
    picks a new one against its new horizontal velocity."""
    env = VectorLanderEnv(1, failing(paper))
    policy = WithRecovery(env, lambda o: np.zeros((len(o), 6)))
    heading = []
    for seed, v_x in ((0, -0.5), (1, 0.5)):
        truth = env.reset(seed=seed)[1]["truth"]
        truth.dispersed.failed[:] = 0
        state = truth.state.copy()
        state[0, 0:6] = [0.0, 0.0, 300.0, v_x, 0.0, -5.0]  # slow and high: tilts
        for k in range(3):
            policy(np.zeros((1, 1)), truth_now(state, np.array([k * paper.sim.dt]), np.array([k == 0]), truth.dispersed))
            if k == 1:
                state[0, 3] = -v_x  # a drift against the heading within the episode: it is held
        heading.append(policy.recovery.heading[0].copy())
    np.testing.assert_array_equal(heading, [[1.0, 0.0], [-1.0, 0.0]])


def test_the_baseline_told_of_an_early_failure_lands_every_lander(paper):
    """Early failures (first 5 s, high and fast): the balanced band brakes upright, and the baseline
    with its recovery lands all of them."""
    results = run_episodes(failing(paper, (0.0, 5.0)), recovering(BaselineController), 24, 11)
    assert (results["outcome"] == Outcome.LANDED).all()


def test_run_episodes_records_the_state_the_thruster_goes_out_in(paper):
    """The state at the start of the first control period without the thruster's thrust (the
    period before still had it); NaN where the failure came after touchdown."""
    scenario = failing(paper, (30.0, 50.0))
    results = run_episodes(scenario, recovering(BaselineController), 8, 3, kernel="python")
    went_out = ~np.isnan(results["failure_state"][:, 0])
    assert went_out.any() and not went_out.all()  # some landed before their failure time
    np.testing.assert_array_equal(went_out, results["fail_time"] <= results["flight_time"] - scenario.sim.dt + 1e-9)
    env = VectorLanderEnv(8, scenario, kernel="python")
    obs, info = env.reset(seed=3)
    policy, rows, j = recovering(BaselineController)(env), np.arange(8), info["truth"].dispersed.failed.copy()
    before, checked, done = np.zeros(8), np.zeros(8, dtype=bool), np.zeros(8, dtype=bool)
    while not done.all():
        state = info["truth"].state.copy()
        obs, _, terminated, truncated, info = env.step(policy(obs, info["truth"]))
        now = went_out & ~checked & ~done & (info["thrust"][rows, j] == 0.0)
        np.testing.assert_array_equal(results["failure_state"][now], state[now])
        assert (before[now] > 0.0).all()  # it still had thrust the period before
        before = info["thrust"][rows, j]
        checked |= now
        done |= terminated | truncated
    assert checked[went_out].all()


def test_the_landable_record_marks_some_in_flight_failures_and_they_land(tmp_path, paper):
    from softland.robustness import fly_cell

    engine_out = dataclasses.replace(DispersionConfig(), engine_out=EngineOutConfig(probability=1.0, time=(0.0, 45.0)))
    cell = fly_cell("baseline", "engine_out", engine_out, 60, tmp_path, paper)
    flying, landable = (np.array([c == "1" for c in cell[k]]) for k in ("in_flight", "landable"))
    assert landable.any() and (flying & ~landable).any()  # some failures are landable, some (slow, low, late) not
    landed = np.array([int(o) for o in cell["outcome"]]) == Outcome.LANDED
    assert landed[landable].mean() >= 0.9  # the recovery lands what the envelope says can land
    assert landed[flying & ~landable].mean() < 0.5


def test_evaluate_tells_a_flier_of_failed_thrusters_only_when_asked(capsys):
    """A row's engine-out awareness is declared (``--recovery``), never taken from the scenario."""
    from softland.evaluate import main

    early = ["--controller", "baseline", "--episodes", "12", "--seed", "2", "--dispersions", "engine-out-first-10s"]
    assert main(early) == 0
    alone = capsys.readouterr().out
    assert main([*early, "--recovery"]) == 0
    told = capsys.readouterr().out
    assert "told of failed thrusters" in told and "told of" not in alone
    assert "(0/12)" in alone and "(12/12)" in told  # unseen, every failure tumbles the baseline; told, it lands them all
    assert main(["--controller", "baseline", "--episodes", "4", "--recovery"]) == 2
    assert "--recovery needs a campaign whose thrusters fail off" in capsys.readouterr().err
