"""A loaded policy as Stable-Baselines3 users expect it: predict, one observation or a batch, the
env it was trained on, and one clear line for an observation of the wrong size."""

from pathlib import Path

import numpy as np
import pytest

import softland

gym = pytest.importorskip("gymnasium")
ROOT = Path(__file__).resolve().parent.parent
POLICIES = ROOT / "results" / "policies"


def test_predict_takes_one_observation_or_a_batch_and_flies_its_own_env():
    policy = softland.load_policy(POLICIES / "sac-tuned_seed0.pt")
    env = policy.make_env()
    assert env.spec.max_episode_steps == 250 and env.observation_space.shape == (policy.obs_dim,)
    obs, _ = env.reset(seed=3)
    action, state = policy.predict(obs, deterministic=True)
    assert state is None and action.shape == (6,) and isinstance(action, np.ndarray)
    batch, _ = policy.predict(np.stack([obs, obs]))
    np.testing.assert_array_equal(batch[0], action)
    np.testing.assert_array_equal(policy(obs), action)
    done = False
    while not done:
        obs, _, terminated, truncated, info = env.step(policy.predict(obs)[0])
        done = terminated or truncated
    assert "is_success" in info
    with pytest.raises(ValueError, match="deterministic=True"):
        policy.predict(obs, deterministic=False)


def test_an_observation_of_the_wrong_size_is_refused_in_one_line_that_names_the_way_out():
    pytest.importorskip("cvxpy")
    policy = softland.load_policy(POLICIES / "sac-precision_seed0.pt")
    paper_obs, _ = gym.make("softland/Lander6DOF-v0").reset(seed=0)
    with pytest.raises(ValueError, match=rf"takes observations of {policy.obs_dim} values .* got an array of shape \(16,\).*make_env"):
        policy.predict(paper_obs)
    env = policy.make_env()
    assert env.observation_space.shape == (policy.obs_dim,)


def test_make_env_without_gymnasium_says_what_to_install(monkeypatch):
    import sys

    policy = softland.load_policy(POLICIES / "sac-tuned_seed0.pt")
    monkeypatch.setitem(sys.modules, "gymnasium", None)  # as where the gym extra is not installed
    with pytest.raises(ImportError, match=r"needs Gymnasium: pip install 'softland-rl\[gym\]'"):
        policy.make_env()
