"""The MDP of Section 3 on the batched environment."""

import dataclasses

import numpy as np
import pytest

from softland.env.observation import OBS_DIM, observation_bound
from softland.env.outcome import Outcome
from softland.env.reference import reference_velocity
from softland.env.reward import REWARD_TERMS
from softland.env.vector import VectorLanderEnv
from softland.scenario import DispersionConfig, ObservationConfig, ReferenceConfig, load_dispersions
from softland.sim.rotation import dcm_earth_to_body, quat_from_euler
from softland.sim.thrusters import action_from_thrust, thrust_from_action


def test_action_maps_to_thrust_eq39(paper):
    lander = paper.lander
    np.testing.assert_allclose(thrust_from_action(np.array([-1.0, 0.0, 1.0]), lander), [1080.0, 1980.0, 2880.0])
    a = np.linspace(-1, 1, 7)
    np.testing.assert_allclose(action_from_thrust(thrust_from_action(a, lander), lander), a)


def test_reference_velocity_eq31():
    cfg = ReferenceConfig()
    r = np.array([[100.0, -40.0, 250.0], [10.0, 0.0, 20.0], [0.0, 0.0, 0.0]])
    v = reference_velocity(r, cfg)
    np.testing.assert_allclose(v[0], [-5.0, 2.0, -300.0 / 20.0])
    np.testing.assert_allclose(v[1], [-0.5, 0.0, -50.0 / 20.0])
    np.testing.assert_allclose(v[2], [0.0, 0.0, -1.5])
    const = reference_velocity(r, ReferenceConfig(mode="constant", velocity=(1.0, 2.0, 3.0)))
    np.testing.assert_allclose(const, [[1.0, 2.0, 3.0]] * 3)


def test_observation_is_eq38(paper):
    env = VectorLanderEnv(5, paper)
    obs, _ = env.reset(seed=3)
    assert obs.shape == (5, OBS_DIM) and obs.dtype == np.float32
    s = env.state
    c = dcm_earth_to_body(s[:, 6:10])
    dv_b = np.einsum("nij,nj->ni", c, s[:, 3:6] - reference_velocity(s[:, 0:3], paper.reference))
    np.testing.assert_allclose(obs[:, 0:3], dv_b, rtol=1e-5, atol=1e-5)
    phi = np.arctan2(c[:, 1, 2], c[:, 2, 2])
    theta = -np.arcsin(c[:, 0, 2])
    psi = np.arctan2(c[:, 0, 1], c[:, 0, 0])
    expected = np.stack([np.sin(phi), np.cos(phi), np.sin(theta), np.cos(theta), np.sin(psi), np.cos(psi)], 1)
    np.testing.assert_allclose(obs[:, 3:9], expected, atol=1e-6)
    np.testing.assert_allclose(obs[:, 9:12], s[:, 10:13], atol=1e-7)
    np.testing.assert_allclose(obs[:, 12:16], s[:, 6:10], atol=1e-7)


def test_observation_extras_append_position_and_fuel(paper):
    extras = dataclasses.replace(paper, observation=ObservationConfig(position=True, position_scale=50.0, mass=True))
    plain, env = VectorLanderEnv(4, paper), VectorLanderEnv(4, extras)
    assert env.obs_dim == OBS_DIM + 4 and plain.obs_dim == OBS_DIM
    obs_plain, _ = plain.reset(seed=1)
    obs, _ = env.reset(seed=1)
    np.testing.assert_array_equal(obs[:, :OBS_DIM], obs_plain)  # Eq. (38) untouched
    np.testing.assert_allclose(obs[:, 16:19], env.state[:, 0:3] / 50.0, rtol=1e-6)
    np.testing.assert_array_equal(obs[:, 19], 1.0)  # full tank
    for _ in range(20):
        obs, *_ = env.step(np.ones((4, 6)))
    dry, fuel = paper.lander.wet_mass - paper.lander.fuel_mass, paper.lander.fuel_mass
    np.testing.assert_allclose(obs[:, 19], (env.state[:, 13] - dry) / fuel, rtol=1e-6)
    assert (obs[:, 19] < 1.0).all()


def test_stopping_speed_is_sqrt_2gh_of_the_height_the_navigation_reports(paper):
    campaign = load_dispersions("experiments/dispersions/nominal.yaml")
    scenario = dataclasses.replace(paper, observation=ObservationConfig(position=True, mass=True, stopping_speed=True), dispersions=campaign)
    env = VectorLanderEnv(64, scenario)
    assert env.obs_dim == OBS_DIM + 5
    obs, info = env.reset(seed=3)
    for _ in range(40):
        h = obs[:, 18] * 100.0  # the observed height (position block), nav noise and all
        np.testing.assert_allclose(obs[:, 20], np.sqrt(2.0 * env.params.gravity * np.maximum(h, 0.0)) / 10.0, rtol=1e-5, atol=1e-6)
        assert not np.allclose(h, info["truth"].state[:, 2])  # the noise is there: the block reads the navigated height
        obs, _, _, _, info = env.step(np.full((64, 6), -0.3))
    ground = dataclasses.replace(scenario, dispersions=DispersionConfig())
    env = VectorLanderEnv(3, ground)
    env.reset(seed=0)
    env.state[:, 2] = [-0.2, 0.0, 2.0]  # below the ground, at it, and 2 m up
    np.testing.assert_allclose(env.observe()[:, 20], [0.0, 0.0, np.sqrt(4.0 * env.params.gravity) / 10.0], rtol=1e-6)


def test_observation_bound_follows_the_layout(paper):
    full = dataclasses.replace(paper, observation=ObservationConfig(position=True, mass=True))
    bound = observation_bound(full)
    finite = np.isfinite(bound)
    assert bound.shape == (OBS_DIM + 4,)
    np.testing.assert_array_equal(np.flatnonzero(~finite), [0, 1, 2, 9, 10, 11, 16, 17, 18])  # dv_b, rates, r
    np.testing.assert_array_equal(bound[finite], 1.0)
    np.testing.assert_array_equal(observation_bound(paper), bound[:OBS_DIM])
    env = VectorLanderEnv(8, full)
    obs, _ = env.reset(seed=2)
    for _ in range(30):
        assert (np.abs(obs) <= bound).all()
        obs, *_ = env.step(np.zeros((8, 6)))


def test_initial_states_respect_the_box(paper):
    env = VectorLanderEnv(2000, paper)
    obs, _ = env.reset(seed=0)
    s, init = env.state, paper.initial
    assert (s[:, 0:3] >= init.position_low).all() and (s[:, 0:3] <= init.position_high).all()
    assert (obs[:, 0:3] >= np.array(init.dv_body_low) - 1e-4).all()
    assert (obs[:, 0:3] <= np.array(init.dv_body_high) + 1e-4).all()
    assert obs[:, 2].min() < -11.0 and obs[:, 2].max() > 4.0  # the whole Table 1 range is used
    assert (s[:, 13] == 1700.0).all() and (s[:, 12] == 0.0).all()


def test_bad_actions_raise(paper):
    env = VectorLanderEnv(2, paper)
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"shape \(2, 6\)"):
        env.step(np.zeros((2, 5)))
    with pytest.raises(ValueError, match="NaN or inf.*lander 1, thruster 3"):
        a = np.zeros((2, 6))
        a[1, 3] = np.nan
        env.step(a)
    with pytest.raises(ValueError, match="NaN or inf"):
        env.step(np.full((2, 6), np.inf))
    with pytest.raises(RuntimeError, match="reset"):
        VectorLanderEnv(1, paper).step(np.zeros((1, 6)))


def test_out_of_range_actions_are_clipped(paper):
    a, b = VectorLanderEnv(1, paper), VectorLanderEnv(1, paper)
    a.reset(seed=1)
    b.reset(seed=1)
    oa = a.step(np.full((1, 6), 7.0))[0]
    ob = b.step(np.full((1, 6), 1.0))[0]
    np.testing.assert_array_equal(oa, ob)


def test_same_seed_same_numbers_and_lander_streams_independent_of_batch(paper):
    def roll(n, seed):
        env = VectorLanderEnv(n, paper)
        obs, _ = env.reset(seed=seed)
        rng = np.random.default_rng(0)
        out = [obs]
        for _ in range(30):
            out.append(env.step(rng.uniform(-1, 1, (n, 6)))[0])
        return np.stack(out)

    np.testing.assert_array_equal(roll(4, 7), roll(4, 7))
    assert not np.array_equal(roll(4, 7), roll(4, 8))
    e1, e4 = VectorLanderEnv(1, paper), VectorLanderEnv(4, paper)
    np.testing.assert_allclose(e1.reset(seed=5)[0][0], e4.reset(seed=5)[0][0], rtol=1e-6, atol=1e-6)  # docs/reproducibility.md, level 2


def test_reward_is_the_sum_of_its_terms(paper):
    env = VectorLanderEnv(3, paper)
    env.reset(seed=0)
    _, reward, _, _, info = env.step(np.zeros((3, 6)))
    terms = info["reward_terms"]
    assert set(terms) == set(REWARD_TERMS)
    np.testing.assert_allclose(reward, sum(terms[k] for k in REWARD_TERMS))
    np.testing.assert_allclose(terms["constant"], paper.reward.constant)
    np.testing.assert_allclose(terms["fuel"], paper.reward.fuel * 6 * 1980.0 / (225 * 9.80665))
    assert (terms["velocity"] < 0).all() and (terms["goal"] == 0).all()


def _place(env, i, r, v, euler=(0.0, 0.0, 0.0), w=(0.0, 0.0, 0.0)):
    s = env.state
    s[i, 0:3], s[i, 3:6] = r, v
    s[i, 6:10] = quat_from_euler(*(np.array([a]) for a in euler))[0]
    s[i, 10:13] = w


def test_touchdown_outcomes_eq30_and_crash_eq33(calm):
    env = VectorLanderEnv(6, calm)
    env.reset(seed=0)
    hover = action_from_thrust(np.full((6, 6), 1700 * 3.7114 / (6 * np.cos(np.deg2rad(27)))), calm.lander)
    _place(env, 0, (3.0, 4.0, 0.05), (0.0, 0.0, -1.5))  # soft
    _place(env, 1, (0.0, 0.0, 0.5), (0.0, 0.0, -5.0))  # too fast
    _place(env, 2, (0.0, 0.0, 0.05), (0.0, 0.0, -1.5), euler=(np.deg2rad(15), 0, 0))  # tilted 15 deg
    _place(env, 3, (0.0, 0.0, 200.0), (0.0, 0.0, -5.0), euler=(0, np.deg2rad(31), 0))  # attitude crash
    _place(env, 4, (0.0, 0.0, 0.05), (0.0, 0.0, -1.5), euler=(0, 0, 3.0))  # any yaw is fine
    _place(env, 5, (0.0, 0.0, 200.0), (0.0, 0.0, -5.0))  # flying on
    _, reward, terminated, truncated, info = env.step(hover)
    assert info["outcome"].tolist() == [
        Outcome.LANDED, Outcome.HARD_LANDING, Outcome.HARD_LANDING, Outcome.ATTITUDE_CRASH, Outcome.LANDED, 0
    ]
    assert terminated.tolist() == [True] * 5 + [False]
    assert not truncated.any()
    assert info["reward_terms"]["goal"].tolist() == [200.0, 0, 0, 0, 200.0, 0]
    assert info["reward_terms"]["crash"].tolist() == [0, -100.0, -100.0, -100.0, 0, 0]
    assert info["landing_error"][0] == pytest.approx(5.0, abs=0.01)
    # same-step autoreset: the finished landers start over, the final observation is kept
    assert (env.state[:5, 2] >= calm.initial.position_low[2]).all()
    assert info["final_obs"].shape == (6, OBS_DIM)


def test_time_limit_truncates(calm):
    short = dataclasses.replace(calm, sim=dataclasses.replace(calm.sim, t_final=1.0))
    env = VectorLanderEnv(2, short)
    env.reset(seed=0)
    for _ in range(5):
        _, _, terminated, truncated, info = env.step(np.zeros((2, 6)))
    assert truncated.all() and not terminated.any()
    assert (info["outcome"] == Outcome.TIMEOUT).all()
    np.testing.assert_allclose(info["flight_time"], 5 * 0.2)
    assert (info["reward_terms"]["crash"] == 0).all()


def test_time_limit_can_be_a_failure(calm):
    short = dataclasses.replace(calm, sim=dataclasses.replace(calm.sim, t_final=1.0, timeout="fail"))
    env = VectorLanderEnv(2, short)
    env.reset(seed=0)
    for _ in range(1, 5):
        obs, reward, terminated, truncated, info = env.step(np.zeros((2, 6)))
        assert not (terminated | truncated).any()
    obs, reward, terminated, truncated, info = env.step(np.zeros((2, 6)))
    assert terminated.all() and not truncated.any()
    assert (info["outcome"] == Outcome.TIMEOUT).all()
    np.testing.assert_array_equal(info["reward_terms"]["crash"], calm.reward.crash)  # charged eta
    np.testing.assert_array_equal(env.time, 0.0)  # the reset landers start with the whole time left


@pytest.mark.parametrize("timeout", ["truncate", "fail"])
def test_a_touchdown_in_the_period_that_reaches_t_f_is_a_touchdown_not_a_timeout(calm, timeout):
    """The time limit's layer ends only the episodes still flying: a lander that lands softly (or
    hard) in the last period keeps its ending, is not truncated and is not charged eta for the time."""
    short = dataclasses.replace(calm, sim=dataclasses.replace(calm.sim, t_final=1.0, timeout=timeout))
    env = VectorLanderEnv(3, short)
    env.reset(seed=0)
    for _ in range(4):
        env.step(np.zeros((3, 6)))
    env.state[:2, 2] = 0.05  # two landers just above the ground, one high up
    env.state[:2, 3:6] = [0.0, 0.0, -1.0]  # a soft descent
    env.state[1, 5] = -4.0  # too fast: a hard landing
    _, _, terminated, truncated, info = env.step(np.zeros((3, 6)))
    assert info["outcome"].tolist() == [Outcome.LANDED, Outcome.HARD_LANDING, Outcome.TIMEOUT]
    assert terminated[:2].all() and not truncated[:2].any()
    assert info["reward_terms"]["crash"][0] == 0.0 and info["reward_terms"]["crash"][1] == calm.reward.crash
    assert bool(terminated[2]) == (timeout == "fail") and bool(truncated[2]) == (timeout == "truncate")
    assert info["reward_terms"]["crash"][2] == (calm.reward.crash if timeout == "fail" else 0.0)


def test_running_out_of_fuel_ends_the_episode(calm):
    low = dataclasses.replace(calm, lander=dataclasses.replace(calm.lander, fuel_mass=2.0))
    env = VectorLanderEnv(1, low)
    env.reset(seed=0)
    outcomes = []
    for _ in range(10):
        _, _, terminated, _, info = env.step(np.ones((1, 6)))
        outcomes.append(int(info["outcome"][0]))
        if terminated[0]:
            break
    assert outcomes[-1] == Outcome.OUT_OF_FUEL
    assert info["fuel_used"][0] == pytest.approx(2.0)
    assert info["reward_terms"]["crash"][0] == -100.0


def test_every_reset_and_step_hands_out_the_truth_behind_its_observation(paper):
    """info["truth"]: the state and clock the observation was made from (the new episode's after an
    autoreset), which landers start an episode with it, and when a failed thruster is out."""
    from softland.scenario import DispersionConfig, EngineOutConfig

    failing = dataclasses.replace(paper, sim=dataclasses.replace(paper.sim, t_final=1.0),
                                  dispersions=DispersionConfig(engine_out=EngineOutConfig(probability=1.0, time=(0.3, 0.5))))
    env = VectorLanderEnv(3, failing, kernel="python")
    obs, info = env.reset(seed=5)
    truth = info["truth"]
    assert truth.episode_start.all() and not truth.thruster_out.any() and (truth.time == 0).all()
    # Eq. (38) carries the rates and the quaternion as they are: the observation was made from this state
    np.testing.assert_array_equal(obs[:, 9:16], np.hstack([truth.state[:, 10:13], truth.state[:, 6:10]]).astype(np.float32))
    seen_out = []
    for k in range(1, 7):  # the 1 s limit ends every episode at the fifth step
        obs, _, terminated, truncated, info = env.step(np.zeros((3, 6)))
        truth = info["truth"]
        np.testing.assert_array_equal(truth.episode_start, terminated | truncated)
        np.testing.assert_array_equal(obs[:, 9:16], np.hstack([truth.state[:, 10:13], truth.state[:, 6:10]]).astype(np.float32))
        if k == 5:  # after the autoreset: the new episode's state, not the one the episode ended in
            assert (np.abs(truth.state[:, :3] - info["final_state"][:, :3]).max(axis=1) > 1.0).all()
        np.testing.assert_allclose(truth.time, 0.0 if k == 5 else (k % 5) * 0.2, atol=1e-12)
        np.testing.assert_array_equal(truth.thruster_out, truth.time >= truth.dispersed.fail_time)
        seen_out.append(truth.thruster_out.copy())
    assert np.array(seen_out)[:4].any() and not np.array(seen_out)[4].any()  # out at 0.4-0.8 s; a new episode at 1 s
