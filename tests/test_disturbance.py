"""The disturbance estimate in the observation (softland.env.disturbance): a closed-form constant
disturbance, the torque a centre-of-mass offset gives, zero on the nominal lander and after a reset,
resumed exactly through a checkpoint."""

import dataclasses

import numpy as np
import pytest

from softland.checkpoint import decode, encode
from softland.env.disturbance import TIME_S, DisturbanceEstimate
from softland.env.observation import OBS_DIM, observation_bound, observation_dim
from softland.env.vector import VectorLanderEnv
from softland.scenario import DispersionConfig, ObservationConfig
from softland.sim.dynamics import make_params
from softland.sim.thrusters import action_from_thrust


def _scenario(paper, **dispersions):
    obs = ObservationConfig(mass=True, disturbance=True)
    return dataclasses.replace(paper, observation=obs, dispersions=DispersionConfig(**dispersions))


def test_a_constant_unmodelled_acceleration_is_estimated_with_the_low_pass_of_its_time_constant(paper):
    """Rates growing at a constant alpha about one axis while the thrusters command no torque
    (all six alike: G T = 0, Eq. 3) and no gyroscopic term (one axis): after k updates the estimate
    is alpha (1 - (1 - dt/tau)^k)."""
    sc = _scenario(paper)
    dt, alpha = sc.sim.dt, np.array([0.3, -0.2, 0.0])
    est = DisturbanceEstimate(sc, make_params(sc), None)
    frames = np.zeros((2, 3, OBS_DIM + 1 + 3))
    hover = np.full((2, 6), action_from_thrust(0.5 * (sc.lander.t_min + sc.lander.t_max), sc.lander))
    for axis, row in ((0, 0), (1, 1)):
        frames[row, :, 9 + axis] = alpha[axis] * dt * np.arange(3)
    state = est.empty(2)
    DisturbanceEstimate.begin(state, np.ones(2, dtype=bool), np.stack([frames[0, 0], frames[1, 0]]))
    for k in (1, 2):
        state = est.update(state, np.stack([frames[0, k], frames[1, k]]), hover)
    g = dt / TIME_S
    want = 1.0 - (1.0 - g) ** 2
    np.testing.assert_allclose(state[0, :3], [alpha[0] * want, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(state[1, :3], [0.0, alpha[1] * want, 0.0], atol=1e-12)


def test_the_estimate_is_unbounded_columns_after_the_rest(paper):
    sc = _scenario(paper)
    assert observation_dim(sc) == OBS_DIM + 1 + 3
    assert np.isinf(observation_bound(sc)[-3:]).all() and observation_bound(sc)[OBS_DIM] == 1.0


def test_the_estimate_is_zero_on_the_nominal_lander_and_finds_a_centre_of_mass_offsets_torque(paper):
    nominal, offset = VectorLanderEnv(3, _scenario(paper)), VectorLanderEnv(3, _scenario(paper, com_offset_m=0.03))
    action, steps = np.zeros((3, 6)), 10  # two seconds: the lander tilts by well under the crash limit
    for env in (nominal, offset):
        env.reset(seed=4)
    for _ in range(steps):
        a, b = nominal.step(action)[0], offset.step(action)[4]
    assert not b["truth"].episode_start.any()
    assert np.abs(a[:, -3:]).max() < 1e-9
    truth = b["truth"]
    d, m = truth.dispersed, truth.state[:, 13]
    thrust = b["thrust"]
    # the torque the nominal model misses: the dispersed torque matrix's against the nominal one, over the true inertia
    missed = np.einsum("nij,nj->ni", d.params.torque_matrix, thrust) - np.einsum("ij,nj->ni", offset.params.torque_matrix, thrust)
    low_pass = 1.0 - (1.0 - offset.scenario.sim.dt / TIME_S) ** steps  # a constant disturbance after ``steps`` updates
    want = low_pass * missed / (m[:, None] * d.params.inertia_per_mass)
    got = offset.observe()[:, -3:]
    assert np.linalg.norm(want[:, :2], axis=1).min() > 0.02  # a torque worth finding
    np.testing.assert_allclose(got[:, :2], want[:, :2], rtol=0.03, atol=5e-3)


def test_a_new_episode_starts_with_no_estimate_and_the_estimate_resumes_exactly(paper):
    sc = dataclasses.replace(_scenario(paper, com_offset_m=0.08), sim=dataclasses.replace(paper.sim, t_final=1.0))
    a = VectorLanderEnv(3, sc)
    a.reset(seed=2)
    actions = np.random.default_rng(1).uniform(-0.3, 0.3, (9, 3, 6))
    for k in range(4):
        obs, *_ = a.step(actions[k])
    assert np.abs(obs[:, -3:]).min() > 0
    obs, _, _, truncated, _ = a.step(actions[4])  # the fifth period reaches T_f = 1 s: every episode ends
    assert truncated.all() and (obs[:, -3:] == 0).all()
    b = VectorLanderEnv(3, sc)
    b.load_state_dict(decode(encode(a.state_dict())))
    for k in range(5, 9):
        np.testing.assert_array_equal(a.step(actions[k])[0], b.step(actions[k])[0])
    with pytest.raises(ValueError, match="lacks a disturbance estimate"):
        b.load_state_dict({**a.state_dict(), "disturbance": None})
