"""The observation's memory (issue 20, item 5): the previous action and the failure flag, filled by
the env from what it remembers, the same in both kernels, zero after a reset, resumed exactly."""

import dataclasses

import numpy as np
import pytest

from softland.checkpoint import decode, encode
from softland.config import ConfigError, from_dict
from softland.env import kernel as compiled
from softland.env.observation import OBS_DIM, observation_bound, observation_dim
from softland.env.vector import VectorLanderEnv
from softland.scenario import DispersionConfig, EngineOutConfig, ObservationConfig

KERNELS = ["python", "numba"] if compiled.AVAILABLE else ["python"]


def _scenario(paper, **dispersions):
    obs = dataclasses.replace(paper.observation, previous_action=True, failure=True)
    return dataclasses.replace(paper, observation=obs, dispersions=DispersionConfig(**dispersions))


def test_the_memory_adds_twelve_bounded_columns_and_its_keys_are_checked(paper):
    sc = _scenario(paper)
    assert observation_dim(sc) == OBS_DIM + 12
    assert (observation_bound(sc)[OBS_DIM:] == 1.0).all()
    with pytest.raises(ConfigError, match="previous_actions: unknown key"):
        from_dict(ObservationConfig, {"previous_actions": True})


@pytest.mark.parametrize("kernel", KERNELS)
def test_the_previous_action_is_observed_clipped_and_zero_after_a_reset(paper, kernel):
    env = VectorLanderEnv(3, _scenario(paper), kernel=kernel)
    obs, _ = env.reset(seed=5)
    assert (obs[:, OBS_DIM:] == 0.0).all()
    for k in range(4):
        action = np.full((3, 6), -0.9 + 0.3 * k)
        action[0] = 7.0  # clipped to 1 by the env, and observed so
        obs, _, terminated, truncated, _ = env.step(action)
        assert not (terminated | truncated).any()
        np.testing.assert_array_equal(obs[:, OBS_DIM : OBS_DIM + 6], np.clip(action, -1, 1).astype(np.float32))
        assert (obs[:, OBS_DIM + 6 :] == 0.0).all()  # no campaign: no thruster is ever out
    env.state[1, 2] = -1.0  # lander 1 is below the ground: its next step ends the episode and resets it
    obs, _, terminated, _, info = env.step(np.full((3, 6), 0.5))
    assert terminated.tolist() == [False, True, False]
    assert (obs[1, OBS_DIM:] == 0.0).all() and (obs[[0, 2], OBS_DIM : OBS_DIM + 6] == 0.5).all()
    assert (info["final_obs"][1, OBS_DIM : OBS_DIM + 6] == 0.5).all()  # the ended episode's last observation keeps it


@pytest.mark.parametrize("kernel", KERNELS)
def test_with_an_rcs_the_previous_action_holds_its_couple_too(paper, kernel):
    from softland.scenario import RcsConfig

    sc = _scenario(paper)
    sc = dataclasses.replace(sc, lander=dataclasses.replace(sc.lander, rcs=RcsConfig(yaw_torque_nm=400.0, isp=220.0, arm=1.5)))
    assert observation_dim(sc) == OBS_DIM + 7 + 6
    env = VectorLanderEnv(2, sc, kernel=kernel)
    obs, _ = env.reset(seed=5)
    assert obs.shape == (2, OBS_DIM + 13) and (obs[:, OBS_DIM:] == 0.0).all()
    action = np.array([[0.2, -0.4, 0.6, -0.8, 1.0, 0.0, 3.0], [0.1, 0.1, 0.1, 0.1, 0.1, 0.1, -0.5]])
    obs, _, terminated, truncated, _ = env.step(action)
    assert not (terminated | truncated).any()
    np.testing.assert_array_equal(obs[:, OBS_DIM : OBS_DIM + 7], np.clip(action, -1, 1).astype(np.float32))
    assert (obs[:, OBS_DIM + 7 :] == 0.0).all()  # the failure flag follows: no thruster is out


@pytest.mark.parametrize("kernel", KERNELS)
def test_the_failure_flag_names_the_thruster_from_the_period_it_gives_no_thrust(paper, kernel):
    env = VectorLanderEnv(6, _scenario(paper, engine_out=EngineOutConfig(probability=1.0, time=(0.1, 0.7))), kernel=kernel)
    obs, _ = env.reset(seed=11)
    d, rows = env.dispersed, np.arange(6)
    assert (d.failed >= 0).all() and len(set(np.round(d.fail_time, 6))) == 6
    flag = obs[:, OBS_DIM + 6 :]
    for _ in range(4):  # at T_min: a thruster out tumbles the lander within about a second
        obs, _, terminated, truncated, info = env.step(np.full((6, 6), -1.0))
        assert not (terminated | truncated).any()
        out = info["thrust"][rows, d.failed] == 0.0  # the period just flown, begun where the last flag was drawn
        np.testing.assert_array_equal(out, flag[rows, d.failed] == 1.0)
        assert (flag.sum(axis=1) == out).all()  # one-hot or nothing
        flag = obs[:, OBS_DIM + 6 :]
        np.testing.assert_array_equal(flag[rows, d.failed] == 1.0, env.time >= d.fail_time)
    assert (flag.sum(axis=1) == 1).all()


def test_the_memory_resumes_exactly_through_a_checkpoint(paper):
    sc = _scenario(paper, engine_out=EngineOutConfig(probability=1.0, time=(0.0, 1.0)))
    a = VectorLanderEnv(4, sc, kernel="python")
    a.reset(seed=2)
    actions = np.random.default_rng(1).uniform(-0.3, 0.3, (8, 4, 6))
    for k in range(4):
        a.step(actions[k])
    b = VectorLanderEnv(4, sc, kernel="python")
    b.load_state_dict(decode(encode(a.state_dict())))
    np.testing.assert_array_equal(a.observe(), b.observe())
    for k in range(4, 8):
        np.testing.assert_array_equal(a.step(actions[k])[0], b.step(actions[k])[0])


def test_a_stuck_thruster_is_flagged_once_the_thrust_it_holds_is_set(paper):
    env = VectorLanderEnv(6, _scenario(paper, engine_out=EngineOutConfig(probability=1.0, time=(0.1, 0.5), mode="stuck")), kernel="python")
    obs, _ = env.reset(seed=11)
    d, rows, dt = env.dispersed, np.arange(6), paper.sim.dt
    for k in range(4):
        start = env.time.copy()  # the period about to be flown
        obs, _, terminated, truncated, info = env.step(np.full((6, 6), -1.0 + 0.1 * k))
        assert not (terminated | truncated).any()
        stuck_since = start - dt >= d.fail_time  # it held its thrust through an earlier period already
        np.testing.assert_array_equal(obs[rows, OBS_DIM + 6 + d.failed] == 1.0, env.time - dt >= d.fail_time)
        stuck = env.dispersed.stuck  # the step's new value: a step never changes the state it was given
        assert np.isnan(stuck[~(start >= d.fail_time)]).all() and np.isfinite(stuck[stuck_since]).all()


def test_the_memory_follows_every_other_term_and_both_kernels_agree(paper):
    """The precision task's layout (position, fuel, plan: 26 values) with the memory after it, under
    the whole nominal campaign with a thruster out and a delay queue: the first 26 columns are the
    env's without memory, and the NumPy and compiled steps give the same memory."""
    from softland.scenario import SCENARIO_DIR, load_dispersions, load_scenario

    precision = load_scenario(SCENARIO_DIR / "precision.yaml")
    campaign = dataclasses.replace(load_dispersions("experiments/dispersions/nominal.yaml"), delay_steps=2,
                                   engine_out=EngineOutConfig(probability=1.0, time=(0.0, 1.0)))
    plain = dataclasses.replace(precision, dispersions=campaign)
    remembering = dataclasses.replace(plain, observation=dataclasses.replace(plain.observation, previous_action=True, failure=True))
    envs = [VectorLanderEnv(3, sc, kernel=k, plan_memo={}) for sc in (plain, remembering) for k in KERNELS]
    firsts = [env.reset(seed=4)[0] for env in envs]
    actions = np.random.default_rng(0).uniform(-0.2, 0.2, (6, 3, 6))
    for k in range(6):
        steps = [env.step(actions[k]) for env in envs]
        outs = [s[0] for s in steps]
        for obs in firsts + outs:
            assert obs.shape[1] in (26, 38)
        for without, with_memory, step in zip(outs[: len(KERNELS)], outs[len(KERNELS) :], steps[len(KERNELS) :]):
            np.testing.assert_array_equal(without, with_memory[:, :26])
            ended = step[2] | step[3]  # an ended lander's next observation is its new episode's first: no memory yet
            np.testing.assert_array_equal(with_memory[:, 26:32], np.where(ended[:, None], 0.0, np.clip(actions[k], -1, 1)).astype(np.float32))
        memory = [obs[:, 26:] for obs in outs[len(KERNELS) :]]
        np.testing.assert_array_equal(memory[0], memory[-1])
        firsts = []


def _history(paper, frames, **observation):
    obs = dataclasses.replace(paper.observation, history=frames, **observation)
    short = dataclasses.replace(paper.sim, t_final=1.0)  # episodes of five steps: autoresets come early
    return dataclasses.replace(paper, observation=obs, sim=short, dispersions=DispersionConfig(thrust_noise_pct=1.0))


@pytest.mark.parametrize("kernel", KERNELS)
def test_the_history_holds_the_last_frames_newest_first_and_a_new_episode_repeats_its_first(paper, kernel):
    """observation.history: 3 frames of the one-frame env's observation (the same landers and
    actions): at a reset all three are the first frame; each step shifts them; an autoreset repeats
    the new episode's first, and final_obs holds the ended episode's last three."""
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, size=(7, 4, 6))
    one, three = (VectorLanderEnv(4, _history(paper, k, previous_action=True), kernel=kernel) for k in (1, 3))
    w = one.obs_dim
    assert three.obs_dim == 3 * w and observation_bound(three.scenario).shape == (3 * w,)
    frames = [one.reset(seed=3)[0]]
    got = three.reset(seed=3)[0]
    np.testing.assert_array_equal(got, np.tile(frames[0], 3))
    for k in range(7):
        frame, *_, info1 = one.step(actions[k])
        got, _, term, trunc, info3 = three.step(actions[k])
        done = term | trunc
        want = [frame, frames[-1], frames[-2] if len(frames) > 1 else frames[-1]]
        if done.any():  # the 1 s limit: every lander at the fifth step
            assert k == 4 and done.all()
            np.testing.assert_array_equal(info3["final_obs"], np.hstack([info1["final_obs"], frames[-1], frames[-2]]))
            np.testing.assert_array_equal(got, np.tile(frame, 3))
            frames = [frame]
            continue
        np.testing.assert_array_equal(got, np.hstack(want))
        frames.append(frame)


def test_the_history_resumes_exactly_through_a_checkpoint(paper):
    sc = _history(paper, 4, failure=True)
    a, actions = VectorLanderEnv(3, sc, kernel="python"), np.random.default_rng(1).uniform(-1, 1, size=(6, 3, 6))
    a.reset(seed=9)
    for k in range(3):
        a.step(actions[k])
    b = VectorLanderEnv(3, sc, kernel="python")
    b.load_state_dict(decode(encode(a.state_dict())))
    for k in range(3, 6):
        np.testing.assert_array_equal(a.step(actions[k])[0], b.step(actions[k])[0])


def test_a_history_of_no_frames_or_of_part_of_one_is_refused_by_key():
    for bad, why in ((0, "must be a whole number of frames in"), (65, "must be a whole number of frames in"), (1.5, "expected an integer")):
        with pytest.raises(ConfigError, match=f"history: {why}"):
            from_dict(ObservationConfig, {"history": bad})


def test_a_gymnasium_env_with_a_history_passes_check_env_and_a_policy_names_its_frames(paper):
    pytest.importorskip("gymnasium")
    from gymnasium.utils.env_checker import check_env

    from softland.checkpoint import CheckpointError
    from softland.env.gym import make_lander_env
    from softland.policy import load_policy

    sc = dataclasses.replace(paper, observation=dataclasses.replace(paper.observation, history=2))
    env = make_lander_env(sc)
    assert env.observation_space.shape == (2 * OBS_DIM,)
    check_env(env.unwrapped, skip_render_check=True)
    with pytest.raises(CheckpointError, match="this scenario gives 32 observations"):
        load_policy("results/policies/sac_seed0.pt").check_scenario(sc)  # trained on one frame of Eq. (38)
