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
    assert info["outcome"] in {"landed", "hard_landing", "attitude_crash", "out_of_fuel", "timeout"}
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
