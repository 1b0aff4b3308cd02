"""The landers' state as a value and the step as a function of it (softland.env.state): a step never
changes the state it is given, the same state and action give the same step, and the state is its
own state_dict."""

import dataclasses

import numpy as np
import pytest

from softland.checkpoint import decode, encode
from softland.env import kernel as compiled
from softland.env.state import LanderState, advance
from softland.env.vector import VectorLanderEnv
from softland.scenario import DispersionConfig, EngineOutConfig, NavNoiseConfig

KERNELS = ["python", "numba"] if compiled.AVAILABLE else ["python"]


def _leaves(x):
    """Every array of a nested state, in order."""
    if x is None:
        return []
    if isinstance(x, (np.ndarray, float, int)):
        return [np.asarray(x)]
    if isinstance(x, dict):
        return _leaves(list(x.values()))
    return [a for item in x for a in _leaves(item)]


def _assert_same(a, b):
    la, lb = _leaves(a), _leaves(b)
    assert len(la) == len(lb)
    for x, y in zip(la, lb):
        np.testing.assert_array_equal(x, y)


def _campaign(paper):
    """Everything a step can change besides the body: a stuck thruster that fails at once, thrust and
    navigation noise, a delay queue."""
    return dataclasses.replace(paper, dispersions=DispersionConfig(
        wet_mass_pct=3.0, thrust_bias_pct=3.0, thrust_noise_pct=2.0, delay_steps=2, nav_noise=NavNoiseConfig(position_m=1.0),
        engine_out=EngineOutConfig(probability=1.0, time=(0.1, 0.8), mode="stuck")))


@pytest.mark.parametrize("kernel", KERNELS)
def test_a_step_leaves_the_state_it_is_given_as_it_was_and_repeats_exactly(paper, kernel):
    env = VectorLanderEnv(5, _campaign(paper), kernel=kernel)
    env.reset(seed=3)
    rng = np.random.default_rng(0)
    sticking = 0
    for _ in range(6):  # over the steps in which thrusters fail and stick (dt = 0.2 s)
        before, kept = env.lander, env.lander.copy()
        action = rng.uniform(-1.0, -0.8, (5, 6))  # low thrust: no episode ends in these steps
        first, out1 = advance(env._step, before, action)
        _assert_same(before, kept)  # nothing it was given moved: not the stuck thrust, not the queue
        second, out2 = advance(env._step, before, action)
        _assert_same(first, second)
        _assert_same((out1.obs, out1.reward, out1.thrust), (out2.obs, out2.reward, out2.thrust))
        assert not np.array_equal(first.commands, before.commands)  # the queue moved on in the new state
        sticking += int((np.isnan(before.dispersed.stuck) & np.isfinite(first.dispersed.stuck)).sum())
        env.step(action)
        _assert_same(env.lander, first)  # the env's step is this step (no episode ended)
    assert sticking == 5  # every lander's thruster stuck in one of these steps, each checked


def test_the_state_is_its_own_state_dict_and_the_env_goes_on_from_it_exactly(paper):
    env = VectorLanderEnv(4, _campaign(paper), kernel="python")
    env.reset(seed=9)
    actions = np.random.default_rng(4).uniform(-1.0, 1.0, (6, 4, 6))
    for k in range(3):
        env.step(actions[k])
    state = LanderState.from_state_dict(decode(encode(env.lander.state_dict())))
    _assert_same(state, env.lander)
    again = VectorLanderEnv(4, _campaign(paper), kernel="python")
    again.load_state_dict(decode(encode(env.state_dict())))
    for k in range(3, 6):
        np.testing.assert_array_equal(env.step(actions[k])[0], again.step(actions[k])[0])
        _assert_same(env.lander, again.lander)


def test_a_refused_action_changes_nothing(paper):
    env = VectorLanderEnv(2, paper, kernel=KERNELS[-1])
    env.reset(seed=1)
    kept = env.lander.copy()
    action = np.zeros((2, 6))
    action[1, 3] = np.nan
    with pytest.raises(ValueError, match="lander 1, thruster 3"):
        env.step(action)
    _assert_same(env.lander, kept)


@pytest.mark.parametrize("kernel", KERNELS)
def test_a_copied_state_is_the_same_step_after_the_env_has_reset_landers(paper, kernel):
    """The reset layer writes new episodes into the arrays a step leaves alone (wind, dispersions):
    a state kept past a reset is copied, and its step is then the same."""
    env = VectorLanderEnv(3, _campaign(paper), kernel=kernel)
    env.reset(seed=5)
    env.lander.body[0, 2] = 0.01  # lander 0 is at the ground: its next step ends its episode and draws a new lander
    kept, action = env.lander.copy(), np.full((3, 6), -0.9)
    first = advance(env._step, kept, action)
    _, _, terminated, truncated, _ = env.step(action)
    assert (terminated | truncated)[0]
    _assert_same(first, advance(env._step, kept, action))


def test_a_state_of_another_observation_or_reference_is_refused(paper):
    history = dataclasses.replace(paper, observation=dataclasses.replace(paper.observation, history=3))
    plain, framed = VectorLanderEnv(2, paper, kernel="python"), VectorLanderEnv(2, history, kernel="python")
    plain.reset(seed=1)
    framed.reset(seed=1)
    with pytest.raises(ValueError, match="lacks an observation history, which this env needs"):
        framed.load_state_dict(plain.state_dict())
    with pytest.raises(ValueError, match="has an observation history, which this env does not keep"):
        plain.load_state_dict(framed.state_dict())
    d = plain.state_dict()
    d["plan"] = [np.zeros(2), *(np.zeros((2, 41, 3)) for _ in range(3))]
    with pytest.raises(ValueError, match="holds plans, and this env flies no optimal reference"):
        plain.load_state_dict(d)
