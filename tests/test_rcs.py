"""The attitude-control system for yaw (lander.rcs): its torque and propellant against a hand
computation, what it refuses, and what it gives a classical controller."""

import dataclasses
import math

import numpy as np
import pytest

from softland.config import ConfigError
from softland.env import kernel as compiled
from softland.env.vector import VectorLanderEnv
from softland.scenario import InitialConfig, RcsConfig, load_scenario
from softland.sim.dynamics import MASS, fuel_limited_thrust, make_params


def _rcs(paper, **rcs):
    lander = dataclasses.replace(paper.lander, rcs=RcsConfig(**{"yaw_torque_nm": 400.0, **rcs}))
    return dataclasses.replace(paper, lander=lander, initial=dataclasses.replace(InitialConfig(), rate=0.0))  # p = q = r = 0


@pytest.mark.parametrize("kernel", ["python", "numba"] if compiled.AVAILABLE else ["python"])
def test_the_couple_spins_the_lander_up_and_burns_its_own_propellant_by_hand(paper, kernel):
    """Mid thrust on the six (no roll, pitch or yaw torque on the nominal lander, Eq. 3) and half the
    couple: dr/dt = tau / (k_z m(t)) with m(t) = m0 - mdot t, so r(dt) = tau ln(m0 / m(dt)) / (k_z mdot);
    mdot = 6 T / (I_sp g0) + |tau| / (arm I_sp,rcs g0)."""
    scenario = _rcs(paper, isp=200.0, arm=1.2)
    env = VectorLanderEnv(3, scenario, kernel=kernel)
    assert env.act_dim == 7
    truth = env.reset(seed=4)[1]["truth"]
    m0 = truth.state[:, MASS].copy()
    action = np.zeros((3, 7))
    action[:, 6] = [0.5, -1.0, 0.0]
    _, _, _, _, info = env.step(action)
    lander, dt = scenario.lander, scenario.sim.dt
    tau = action[:, 6] * 400.0
    mdot = 6 * 0.5 * (lander.t_min + lander.t_max) / (lander.isp * lander.g0) + np.abs(tau) / (1.2 * 200.0 * lander.g0)
    np.testing.assert_allclose(info["mass_rate"], mdot, rtol=1e-12)
    np.testing.assert_allclose(info["truth"].state[:, MASS], m0 - mdot * dt, rtol=1e-12)
    k_z = make_params(scenario).inertia_per_mass[2]
    np.testing.assert_allclose(info["truth"].state[:, 12], tau * np.log(m0 / (m0 - mdot * dt)) / (k_z * mdot), rtol=1e-9, atol=1e-15)
    assert abs(tau[0] * dt / (k_z * m0[0]) - info["truth"].state[0, 12]) < 1e-5  # ~ tau dt / I_z


def test_the_couple_shares_the_tank_and_the_fuel_limit(paper):
    """Near empty, the six and the couple are cut by the same share, so the period burns exactly what is left."""
    p = make_params(paper)
    thrust, mass = np.full((1, 6), 2000.0), np.array([p.dry_mass + 0.5])
    limited, exhausted, scale = fuel_limited_thrust(thrust, mass, p, 0.2, np.array([0.3]))
    burn = limited.sum() * 0.2 / p.exhaust_velocity + 0.3 * scale[0] * 0.2
    assert exhausted[0] and math.isclose(burn, 0.5, rel_tol=1e-12)
    np.testing.assert_allclose(limited, thrust * scale[0], rtol=0)


def test_what_an_rcs_lander_refuses_in_one_line(paper):
    scenario = _rcs(paper)
    env = VectorLanderEnv(2, scenario)
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"action must have shape \(2, 7\), got \(2, 6\)"):
        env.step(np.zeros((2, 6)))
    from softland.config import from_dict
    from softland.scenario import ScenarioConfig

    with pytest.raises(ConfigError, match=r"lander.rcs.yaw_torque_nm: must be >= 0 \(0: no RCS\), got -1.0"):
        from_dict(ScenarioConfig, {"lander": {"rcs": {"yaw_torque_nm": -1.0}}}, "env")
    from softland.checkpoint import CheckpointError
    from softland.policy import load_policy

    with pytest.raises(CheckpointError, match="takes 7 actions"):  # a six-thruster policy on the RCS lander
        load_policy("results/policies/sac-tuned_seed0.pt").check_scenario(scenario)


def test_the_shipped_rcs_scenario_lets_the_observer_land_a_misaligned_campaign():
    """Validation landers under the nominal campaign with 1 deg of misalignment: without the couple the
    observer controller lands fewer than half, with it (experiments/scenarios/rcs.yaml) every one."""
    from softland.env.outcome import Outcome
    from softland.evaluate import observer_policy, run_episodes
    from softland.scenario import load_dispersions

    campaign = dataclasses.replace(load_dispersions("nominal"), misalignment_deg=1.0)
    landed = {}
    for name in (None, "experiments/scenarios/rcs.yaml"):
        scenario = dataclasses.replace(load_scenario(name), dispersions=campaign)
        landed[name] = int((run_episodes(scenario, observer_policy, 40, 31337)["outcome"] == Outcome.LANDED).sum())
    assert landed[None] < 20 and landed["experiments/scenarios/rcs.yaml"] == 40, landed


def test_the_gymnasium_env_of_an_rcs_lander_has_seven_actions_and_passes_check_env():
    pytest.importorskip("gymnasium")
    from gymnasium.utils.env_checker import check_env

    from softland.env.gym import make_lander_env

    env = make_lander_env("experiments/scenarios/rcs.yaml")
    assert env.action_space.shape == (7,)
    check_env(env.unwrapped, skip_render_check=True)
    env.reset(seed=1)
    _, _, _, _, info = env.step(np.array([0.0] * 6 + [1.0], dtype=np.float32))
    assert info["thrust"].shape == (6,)  # the six thrusters; the couple is the seventh action
