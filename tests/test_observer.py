"""The classical controller with disturbance rejection (softland.control.observer)."""

import dataclasses

import numpy as np
import pytest

from softland.control.observer import AccelerationObserver, DisturbanceObserver, ObserverController, ObserverGains
from softland.env.outcome import Outcome
from softland.env.truth import truth_now
from softland.env.vector import VectorLanderEnv
from softland.evaluate import run_episodes
from softland.robustness import columns
from softland.scenario import DispersionConfig, load_dispersions
from softland.sim.dynamics import MASS, POS, QUAT, RATE, VEL
from softland.sim.rotation import dcm_earth_to_body
from softland.sim.thrusters import force_matrix


def test_the_observer_finds_a_constant_torque_at_its_first_order_rate(paper):
    """A lander spun up about x by its thrusts' torque G T plus a constant d: each update sees exactly
    d (no gyroscopic term on one axis), so the low-passed estimate after k periods is d (1 - (1 - dt/tau)^k)."""
    env = VectorLanderEnv(2, paper)
    state = env.reset(seed=0)[1]["truth"].state.copy()
    state[:, RATE] = 0.0
    observer, dt, tau = DisturbanceObserver(env, 1.0), paper.sim.dt, 1.0
    d = np.array([[40.0, 0.0, 0.0], [-25.0, 0.0, 0.0]])
    thrust = np.full((2, 6), 1500.0)
    thrust[:, 1:3] += 100.0  # a roll torque of its own: G T is not zero
    inertia = state[:, MASS][:, None] * env.params.inertia_per_mass
    torque = np.einsum("ij,nj->ni", env.params.torque_matrix, thrust) + d
    start = np.array([True, True])
    for k in range(12):
        observer.update(truth_now(state, np.full(2, k * dt), start, None), thrust)
        start = np.array([False, False])
        state[:, RATE] += dt * torque / inertia  # what the period's torque does (Eq. 5, one axis)
    np.testing.assert_allclose(observer.estimate, d * (1.0 - (1.0 - dt / tau) ** 11), rtol=1e-9, atol=1e-9)


def _landed(dispersions, landers, gains=None):
    scenario = dataclasses.replace(VectorLanderEnv(1).scenario, dispersions=dispersions)
    res = run_episodes(scenario, lambda env: ObserverController(env, gains), landers, 31337)
    return int((res["outcome"] == Outcome.LANDED).sum()), res


def test_the_observer_cancels_a_centre_of_mass_offset_that_the_attitude_loop_alone_cannot():
    """On validation landers under the campaign's offset alone: the observer lands every one;
    without it (a time constant of ~forever) the loop's steady tilt crashes many."""
    offset = columns(load_dispersions("nominal"))["com_offset_m"]
    with_it, res = _landed(offset, 40)
    without, _ = _landed(offset, 40, ObserverGains(observer_time_s=1e9))
    assert with_it == 40 and without <= 30, (with_it, without)
    assert np.median(res["flight_time"]) < 20.0  # the braking guidance flies short


@pytest.mark.parametrize("delay", [1, 2])
def test_the_observer_pairs_each_periods_motion_with_the_command_that_acted_in_it(paper, delay):
    """A nominal lander with only an actuation delay meets no torque but its commands': the estimate
    stays near zero (a few hundredths of a N m) while its commands change from period to period; paired
    with the command sent one period later, it would read ~100-230 N m."""
    scenario = dataclasses.replace(paper, dispersions=DispersionConfig(delay_steps=delay))
    env = VectorLanderEnv(4, scenario, kernel="python")
    controller = ObserverController(env)
    obs, info = env.reset(seed=5)
    worst, moved = 0.0, 0.0
    for _ in range(40):
        action = controller(obs, info["truth"])
        worst = max(worst, float(np.abs(controller.observer.estimate[:, :2]).max()))
        moved = max(moved, float(np.abs(np.diff(controller.sent[:, :, :6], axis=1)).max()))
        obs, *_, info = env.step(action)
    assert worst < 1.0 and moved > 0.05, (worst, moved)


def test_the_observer_knows_the_delay_and_lands_with_it(paper):
    """Two periods of actuation delay on top of an offset: at the baseline's attitude bandwidth the
    loop tumbles; lowered for the delay it lands."""
    delayed = DispersionConfig(com_offset_m=0.05, delay_steps=2)
    aware, _ = _landed(delayed, 30)
    unaware, _ = _landed(delayed, 30, ObserverGains(delay_phase=1e9))
    assert aware >= 29 and unaware <= 10, (aware, unaware)


def test_the_acceleration_observer_finds_a_constant_acceleration_at_its_first_order_rate(paper):
    """Landers tilted as they are drawn, pushed by their thrusts (Eq. 2, rotated to the surface), gravity and a
    constant d: each update after the first sees exactly d, so after k periods the estimate is d (1 - (1 - dt/tau)^(k-1))."""
    env = VectorLanderEnv(2, paper)
    state = env.reset(seed=0)[1]["truth"].state.copy()
    observer, dt, tau = AccelerationObserver(env, 2.0), paper.sim.dt, 2.0
    d = np.array([[0.3, -0.1, 0.2], [-0.05, 0.0, -0.4]])
    thrust = np.full((2, 6), 1500.0)
    thrust[:, 0] += 300.0
    c_be = np.transpose(dcm_earth_to_body(state[:, QUAT]), (0, 2, 1))
    given = np.einsum("nij,nj->ni", c_be, np.einsum("ij,nj->ni", force_matrix(paper.lander), thrust)) / state[:, MASS][:, None]
    given[:, 2] -= paper.world.gravity
    start = np.array([True, True])
    for _ in range(12):
        observer.update(truth_now(state, np.zeros(2), start, None), thrust)
        start = np.array([False, False])
        state[:, VEL] += dt * (given + d)
    np.testing.assert_allclose(observer.estimate, d * (1.0 - (1.0 - dt / tau) ** 11), rtol=1e-9, atol=1e-12)


def test_the_braking_feed_forward_is_the_deceleration_that_reaches_the_touchdown_speed_at_the_ground(paper):
    """Upright landers over the target: the commanded vertical force per kg is g + (w|w| - v_td^2) / 2h (at most a_b,
    none below v_td, climbing or at the ground) + k_v (w - w_ref), w_ref = sqrt(v_td^2 + 2 a_b h)."""
    env = VectorLanderEnv(6, paper)
    controller = ObserverController(env)
    k, a_b = controller.gains, controller.braking
    state = env.reset(seed=0)[1]["truth"].state.copy()
    h, w = np.array([40.0, 2.0, 2.0, 1.0, 0.0, 1.0]), np.array([30.0, 3.0, 0.5, 2.0, 1.5, -3.0])  # the last one climbing
    state[:, POS], state[:, VEL] = np.column_stack([np.zeros(6), np.zeros(6), h]), np.column_stack([np.zeros(6), np.zeros(6), -w])
    force = controller.guidance(truth_now(state, np.zeros(6), np.ones(6, dtype=bool), None))
    w_ref = np.sqrt(k.touchdown_speed**2 + 2.0 * a_b * h)
    to_go = np.clip((w * np.abs(w) - k.touchdown_speed**2) / np.maximum(2.0 * h, 1e-12), 0.0, a_b) * (h > 0)
    wanted = paper.world.gravity + to_go + k.velocity_gain * (w - w_ref)
    np.testing.assert_allclose(force[:, 2], np.maximum(state[:, MASS] * wanted, 1e-6), rtol=1e-12)  # no thrust asked below zero
    assert to_go[0] == a_b and 0.0 < to_go[1] < a_b and to_go[2] == to_go[4] == to_go[5] == 0.0  # above, below, under v_td, down, up
