"""Gymnasium integration (the `gym` extra)."""

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

from gymnasium.utils.env_checker import check_env  # noqa: E402

import softland  # noqa: E402,F401  (registers the ids)


def test_registered_env_passes_check_env():
    env = gym.make("softland/Lander6DOF-v0")
    check_env(env.unwrapped, skip_render_check=True)
    obs, info = env.reset(seed=0)
    assert env.observation_space.contains(obs)


def test_single_env_episode_reports_outcome():
    env = gym.make("softland/Lander6DOF-v0")
    env.reset(seed=0)
    for _ in range(300):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample() * 0)
        assert isinstance(reward, float)
        assert "reward_velocity" in info
        if terminated or truncated:
            break
    assert info["outcome"] in set(softland.Outcome) - {softland.Outcome.RUNNING}
    assert info["is_success"] == (info["outcome"] == softland.Outcome.LANDED)
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(5, dtype=np.float32))


def test_vector_entry_point_uses_the_batched_simulator():
    from softland.env.gym import LanderVectorEnv

    venv = gym.make_vec("softland/Lander6DOF-v0", num_envs=16)
    assert isinstance(venv.unwrapped, LanderVectorEnv)
    obs, _ = venv.reset(seed=1)
    assert obs.shape == (16, 16)
    obs2, reward, terminated, truncated, infos = venv.step(np.zeros((16, 6), dtype=np.float32))
    assert reward.shape == (16,) and obs2.shape == (16, 16)
    again = gym.make_vec("softland/Lander6DOF-v0", num_envs=16)
    np.testing.assert_array_equal(again.reset(seed=1)[0], obs)


def test_scenario_argument_accepts_a_yaml_path():
    from softland.scenario import SCENARIO_DIR

    env = gym.make("softland/Lander6DOF-v0", scenario=str(SCENARIO_DIR / "velocity_tracking.yaml"))
    assert env.unwrapped.core.scenario.reference.mode == "constant"


def test_observation_extras_widen_the_space_and_pass_check_env():
    import dataclasses

    from softland.scenario import ObservationConfig, load_scenario

    scenario = dataclasses.replace(load_scenario(), observation=ObservationConfig(position=True, mass=True))
    env = gym.make("softland/Lander6DOF-v0", scenario=scenario)
    assert env.observation_space.shape == (20,)
    assert env.observation_space.high[19] == 1.0 and env.observation_space.high[16] == np.inf
    check_env(env.unwrapped, skip_render_check=True)


def test_both_envs_report_one_outcome_code_and_is_success_at_every_episode_end():
    from softland.env.outcome import Outcome

    single = gym.make("softland/Lander6DOF-v0")
    venv = gym.make_vec("softland/Lander6DOF-v0", num_envs=3)
    single.reset(seed=5)
    venv.reset(seed=5)  # lander 0 of the batch is the single env's lander
    ends, hover = [], np.full(6, -0.3, dtype=np.float32)  # a little below hover: some land, some fall hard
    for _ in range(250):
        _, _, term, trunc, info = single.step(hover)
        _, _, vterm, vtrunc, vinfo = venv.step(np.tile(hover, (3, 1)))
        done = vterm | vtrunc
        assert vinfo["outcome"].dtype.kind == "i"
        if done.any():
            assert vinfo["_is_success"].tolist() == done.tolist()
            assert (vinfo["is_success"][done] == (vinfo["outcome"][done] == Outcome.LANDED)).all()
            ends += [int(o) for o in vinfo["outcome"][done]]
        if term or trunc:
            assert isinstance(info["outcome"], Outcome) and info["outcome"] == vinfo["outcome"][0]
            break
    assert term or trunc
    assert ends and all(o != Outcome.RUNNING for o in ends)


def test_the_time_limit_is_each_scenarios_horizon_and_the_vector_env_refuses_another():
    import dataclasses

    from softland.scenario import load_scenario

    assert gym.make("softland/Lander6DOF-v0").spec.max_episode_steps == 250  # T_f / dt of Table 1
    paper = load_scenario()
    longer = dataclasses.replace(paper, sim=dataclasses.replace(paper.sim, t_final=100.0))
    with pytest.raises(ValueError, match="max_episode_steps=500"):
        gym.make_vec("softland/Lander6DOF-v0", num_envs=2, scenario=longer, max_episode_steps=250)
    vec = gym.make_vec("softland/Lander6DOF-v0", num_envs=2, scenario=longer)
    assert vec.num_envs == 2 and vec.spec.max_episode_steps == 500
    env = gym.make("softland/Lander6DOF-v0", scenario=longer)  # no max_episode_steps: the scenario's own
    assert env.spec.max_episode_steps == 500
    env.reset(seed=0)
    steps, terminated, truncated = 0, False, False
    while not (terminated or truncated):
        *_, terminated, truncated, info = env.step(np.full(6, 0.2, dtype=np.float32))  # above hover: climbs for a while
        steps += 1
    assert steps > 250 and info["outcome"] != softland.Outcome.TIMEOUT  # no TimeLimit cut it at the paper's 250
    frames = gym.make("softland/Lander6DOF-v0", render_mode="rgb_array_list")  # the entry point keeps the render modes
    frames.reset(seed=0)
    frames.step(np.zeros(6, dtype=np.float32))
    assert len(frames.render()) == 2 and frames.render_mode == "rgb_array_list"


def test_stable_baselines3_sac_logs_a_success_rate_through_eval_callback(tmp_path):
    sb3 = pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.callbacks import EvalCallback

    env = gym.make("softland/Lander6DOF-v0")
    callback = EvalCallback(gym.make("softland/Lander6DOF-v0"), n_eval_episodes=2, eval_freq=300, log_path=str(tmp_path), verbose=0)
    model = sb3.SAC("MlpPolicy", env, learning_starts=100, batch_size=32, policy_kwargs={"net_arch": [32, 32]}, seed=0, verbose=0)
    model.learn(total_timesteps=300, callback=callback)
    logged = np.load(tmp_path / "evaluations.npz")
    assert logged["successes"].shape == (1, 2)  # one evaluation of two episodes, each with is_success
    assert callback.evaluations_successes and len(callback.evaluations_successes[0]) == 2


def test_the_horizon_is_the_steps_an_episode_really_lasts():
    import dataclasses

    from softland.env.outcome import episode_steps
    from softland.env.vector import VectorLanderEnv
    from softland.scenario import load_scenario

    paper = load_scenario()
    for t_final in (50.0, 50.1, 30.0):
        scenario = dataclasses.replace(paper, sim=dataclasses.replace(paper.sim, t_final=t_final))
        env = VectorLanderEnv(1, scenario)
        env.reset(seed=0)
        steps, done = 0, False
        while not done:
            _, _, terminated, truncated, _ = env.step(np.full((1, 6), 0.2))  # climbs: only T_f ends it
            steps, done = steps + 1, bool(terminated[0] or truncated[0])
        assert bool(truncated[0]) and steps == episode_steps(scenario), (t_final, steps)
    assert gym.make("softland/Lander6DOF-v0").unwrapped.metadata["render_fps"] == 5.0


def test_reset_after_an_episode_flies_the_lander_the_core_drew_next(paper):
    """The single env's landers for a seed are VectorLanderEnv(1)'s, in order: reset() after an
    episode's end takes the autoreset's lander instead of drawing another."""
    from softland.env.gym import LanderEnv
    from softland.env.vector import VectorLanderEnv

    env, core = LanderEnv(paper), VectorLanderEnv(1, paper)
    obs, _ = env.reset(seed=4)
    expected, _ = core.reset(seed=4)
    tumble = np.array([1.0, 1.0, 1.0, -1.0, -1.0, -1.0])  # an attitude crash within seconds
    for _ in range(3):
        np.testing.assert_array_equal(obs, expected[0])
        done = False
        while not done:
            _, _, terminated, truncated, info = env.step(tumble)
            expected, _, *_ = core.step(tumble[None])
            done = terminated or truncated
        assert info["outcome"] == softland.Outcome.ATTITUDE_CRASH
        obs, _ = env.reset()
    obs_seeded, _ = env.reset(seed=4)
    np.testing.assert_array_equal(obs_seeded, VectorLanderEnv(1, paper).reset(seed=4)[0][0])
