"""Physics checks of softland.sim; each compares against an independent closed form."""

import dataclasses

import numpy as np
import pytest

from softland.env.outcome import Outcome
from softland.env.vector import VectorLanderEnv
from softland.sim.dynamics import STATE_DIM, body_force, fuel_limited_thrust, inertia, make_params, rk4_step, state_derivative
from softland.sim.rotation import (
    dcm_earth_to_body,
    euler_from_dcm,
    euler_from_quat,
    euler_rates,
    euler_trig_from_dcm,
    quat_from_euler,
    quat_multiply,
)
from softland.sim.thrusters import force_matrix, torque_matrix

S, C = np.sin(np.deg2rad(27.0)), np.cos(np.deg2rad(27.0))
R3 = np.sqrt(3.0) / 2.0


def test_force_matrix_is_eq2_with_upward_axial_row(paper):
    eq2 = np.array(
        [
            [-S, -0.5 * S, 0.5 * S, S, 0.5 * S, -0.5 * S],
            [0.0, -R3 * S, -R3 * S, 0.0, R3 * S, R3 * S],
            [-C] * 6,
        ]
    )
    f = force_matrix(paper.lander)
    np.testing.assert_allclose(f[:2], eq2[:2], atol=1e-15)
    np.testing.assert_allclose(f[2], -eq2[2], atol=1e-15)  # the one deviation: thrust acts along +z_b


def test_torque_matrix_is_eq3(paper):
    eq3 = 2.0 * np.array(
        [
            [0.0, -R3 * C, -R3 * C, 0.0, R3 * C, R3 * C],
            [C, 0.5 * C, -0.5 * C, -C, -0.5 * C, 0.5 * C],
            [0.0] * 6,
        ]
    )
    np.testing.assert_allclose(torque_matrix(paper.lander), eq3, atol=1e-14)


def _state(n=1, r=(0, 0, 300), v=(0, 0, 0), euler=(0, 0, 0), w=(0, 0, 0), m=1700.0):
    s = np.zeros((n, STATE_DIM), order="F")
    s[:, 0:3] = r
    s[:, 3:6] = v
    s[:, 6:10] = quat_from_euler(*(np.full(n, a, dtype=float) for a in euler))
    s[:, 10:13] = w
    s[:, 13] = m
    return s


def test_free_fall_matches_closed_form(calm):
    p = make_params(calm)
    s = _state(r=(10.0, -5.0, 300.0), v=(1.0, 2.0, -3.0))
    zero, no_wind = np.zeros((1, 6)), np.zeros((1, 3))
    t = 0.0
    for _ in range(100):
        s = rk4_step(s, zero, no_wind, p, 0.2)
        t += 0.2
    g = calm.world.gravity
    expected = np.array([10.0 + 1.0 * t, -5.0 + 2.0 * t, 300.0 - 3.0 * t - 0.5 * g * t * t])
    np.testing.assert_allclose(s[0, 0:3], expected, rtol=0, atol=1e-9)
    np.testing.assert_allclose(s[0, 3:6], [1.0, 2.0, -3.0 - g * t], atol=1e-10)
    assert s[0, 13] == 1700.0


def test_equal_thrusts_hover_with_zero_torque(calm):
    p = make_params(calm)
    m = 1650.0
    thrust = np.full((1, 6), m * calm.world.gravity / (6 * C))
    s = _state(m=m, euler=(0.0, 0.0, 0.7))
    force_b, torque_b = body_force(thrust, p.force_matrix), body_force(thrust, p.torque_matrix)
    d = state_derivative(s, force_b, torque_b, thrust.sum(1) / p.exhaust_velocity, np.zeros((1, 3)), p)
    # six torques of ~2000 N m cancel: zero to their rounding (an ulp of 2000 is 4.5e-13), on any CPU
    np.testing.assert_allclose(torque_b, 0.0, atol=1e-9)
    np.testing.assert_allclose(d[0, 3:6], 0.0, atol=1e-12)
    np.testing.assert_allclose(d[0, 10:13], 0.0, atol=1e-12)
    assert d[0, 13] == pytest.approx(-thrust.sum() / (225.0 * 9.80665))


def test_vertical_flight_matches_tsiolkovsky(calm):
    p = make_params(calm)
    thrust = np.full((1, 6), 2880.0)
    s = _state()
    t = 0.0
    for _ in range(50):
        s = rk4_step(s, thrust, np.zeros((1, 3)), p, 0.2)
        t += 0.2
    ve = 225.0 * 9.80665
    m1 = 1700.0 - 6 * 2880.0 / ve * t
    # only the axial component cos(phi) of each thrust accelerates the lander
    dv = C * ve * np.log(1700.0 / m1) - calm.world.gravity * t
    assert s[0, 13] == pytest.approx(m1, rel=1e-12)
    assert s[0, 5] == pytest.approx(dv, abs=1e-8)
    np.testing.assert_allclose(s[0, 3:5], 0.0, atol=1e-10)


def _asymmetric(paper):
    return dataclasses.replace(paper, lander=dataclasses.replace(paper.lander, size=(3.0, 2.0, 1.0)))


def test_torque_free_rotation_conserves_momentum_and_energy(paper):
    p = make_params(_asymmetric(paper))
    s = _state(w=(0.3, -0.2, 0.5), euler=(0.1, 0.2, 0.3))
    zero = np.zeros((1, 6))

    def invariants(s):
        h_body = inertia(s[:, 13], p)[0] * s[0, 10:13]
        h_earth = dcm_earth_to_body(s[:, 6:10])[0].T @ h_body
        return h_earth, 0.5 * np.dot(s[0, 10:13], h_body)

    h0, e0 = invariants(s)
    for _ in range(500):
        s = rk4_step(s, zero, np.zeros((1, 3)), p, 0.02)
    h1, e1 = invariants(s)
    np.testing.assert_allclose(h1, h0, atol=1e-8 * np.linalg.norm(h0))
    assert e1 == pytest.approx(e0, rel=1e-9)
    assert abs(s[0, 10:13] - [0.3, -0.2, 0.5]).max() > 1e-3  # it did precess


def _flight(paper, dt, t_end=4.0):
    p = make_params(_asymmetric(paper))
    s = _state(v=(3.0, -2.0, -10.0), w=(0.4, -0.3, 0.6), euler=(0.2, -0.1, 0.5))
    thrust = np.array([[2800.0, 1100.0, 2000.0, 1500.0, 2600.0, 1200.0]])
    wind = np.array([[15.0, -10.0, 0.0]])
    for _ in range(round(t_end / dt)):
        s = rk4_step(s, thrust, wind, p, dt)
    return s


def test_rk4_is_fourth_order(paper):
    ref = _flight(paper, 0.2 / 64)
    err = [np.abs(_flight(paper, dt) - ref)[0, :13].max() for dt in (0.2, 0.1, 0.05)]
    ratios = [err[0] / err[1], err[1] / err[2]]
    for r in ratios:
        assert 12.0 < r < 20.0, (err, ratios)


def test_substeps_equal_smaller_steps(paper):
    p = make_params(paper)
    s = _state(w=(0.1, 0.2, 0.0))
    thrust = np.full((1, 6), 2000.0)
    a = rk4_step(s, thrust, np.zeros((1, 3)), p, 0.2, substeps=4)
    b = s
    for _ in range(4):
        b = rk4_step(b, thrust, np.zeros((1, 3)), p, 0.05)
    np.testing.assert_allclose(a, b, rtol=0, atol=1e-12)


def test_quaternion_norm_stays_one(paper):
    p = make_params(paper)
    s = _state(n=8, w=(0.5, -0.7, 0.3))
    thrust = np.random.default_rng(0).uniform(1080, 2880, size=(8, 6))
    for _ in range(1000):
        s = rk4_step(s, thrust, np.zeros((8, 3)), p, 0.2)
    np.testing.assert_allclose(np.linalg.norm(s[:, 6:10], axis=1), 1.0, rtol=0, atol=1e-12)


def _body_frame_flight(paper, dt, t_end):
    """Eq. (4) integrated literally: v_b' = T_b/m + C_e^b g + v_b x w, r' = C_b^e v_b."""
    scen = _asymmetric(paper)
    p = make_params(scen)
    thrust = np.array([2800.0, 1100.0, 2000.0, 1500.0, 2600.0, 1200.0])
    f_b, m_b = p.force_matrix @ thrust, p.torque_matrix @ thrust
    mdot = thrust.sum() / p.exhaust_velocity
    g = np.array([0.0, 0.0, -scen.world.gravity])
    wind = np.array([15.0, -10.0, 0.0])  # as in _flight
    s0 = _state(v=(3.0, -2.0, -10.0), w=(0.4, -0.3, 0.6), euler=(0.2, -0.1, 0.5))[0]
    c0 = dcm_earth_to_body(s0[None, 6:10])[0]
    x = np.concatenate([s0[0:3], c0 @ s0[3:6], s0[6:14]])

    def f(x):
        q, w, m = x[6:10], x[10:13], x[13]
        c = dcm_earth_to_body(q[None])[0]
        k = p.inertia_per_mass
        dvb = (f_b + c @ wind) / m + c @ g + np.cross(x[3:6], w)
        dq = 0.5 * quat_multiply(q, np.concatenate([[0.0], w]))
        dw = (m_b - np.cross(w, m * k * w)) / (m * k)
        return np.concatenate([c.T @ x[3:6], dvb, dq, dw, [-mdot]])

    for _ in range(round(t_end / dt)):
        k1 = f(x)
        k2 = f(x + 0.5 * dt * k1)
        k3 = f(x + 0.5 * dt * k2)
        k4 = f(x + dt * k3)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        x[6:10] /= np.linalg.norm(x[6:10])
    c = dcm_earth_to_body(x[None, 6:10])[0]
    return np.concatenate([x[0:3], c.T @ x[3:6]])


def test_surface_frame_translation_agrees_with_body_frame_eq4(paper):
    # Different state variables give different RK4 truncation errors; the gap must
    # vanish at fourth order, i.e. both integrate the same ODE.
    gaps = []
    for dt in (0.01, 0.005):
        ours = _flight(paper, dt, t_end=4.0)[0, 0:6]
        gaps.append(np.abs(ours - _body_frame_flight(paper, dt, t_end=4.0)).max())
    assert gaps[1] < 1e-6
    assert gaps[0] / gaps[1] > 12.0
    assert np.abs(ours[3:6] - [3.0, -2.0, -10.0]).max() > 1.0  # the flight did manoeuvre


def test_dcm_is_cx_cy_cz():
    rng = np.random.default_rng(1)
    phi, theta, psi = rng.uniform(-1.4, 1.4, size=(3, 50))

    def cx(a):
        return np.array([[1, 0, 0], [0, np.cos(a), np.sin(a)], [0, -np.sin(a), np.cos(a)]])

    def cy(a):
        return np.array([[np.cos(a), 0, -np.sin(a)], [0, 1, 0], [np.sin(a), 0, np.cos(a)]])

    def cz(a):
        return np.array([[np.cos(a), np.sin(a), 0], [-np.sin(a), np.cos(a), 0], [0, 0, 1]])

    c = dcm_earth_to_body(quat_from_euler(phi, theta, psi))
    for i in range(50):
        np.testing.assert_allclose(c[i], cx(phi[i]) @ cy(theta[i]) @ cz(psi[i]), atol=1e-14)
    np.testing.assert_allclose(euler_from_quat(quat_from_euler(phi, theta, psi)), np.stack([phi, theta, psi], 1), atol=1e-12)


def test_euler_rates_eq7_match_quaternion_kinematics(paper):
    p = make_params(paper)
    s = _state(w=(0.05, -0.03, 0.02), euler=(0.1, -0.2, 0.3))
    e0 = euler_from_quat(s[:, 6:10])
    h = 1e-4
    s1 = rk4_step(s, np.zeros((1, 6)), np.zeros((1, 3)), p, h)
    numeric = (euler_from_quat(s1[:, 6:10]) - e0) / h
    np.testing.assert_allclose(euler_rates(e0, s[:, 10:13]), numeric, atol=1e-5)


def test_fuel_exhaustion_caps_the_burn(paper):
    p = make_params(paper)
    mass = np.array([p.dry_mass + 1.0, p.dry_mass + 100.0, p.dry_mass])
    thrust = np.full((3, 6), 2880.0)
    limited, exhausted = fuel_limited_thrust(thrust, mass, p, 0.2)
    burn = limited.sum(1) * 0.2 / p.exhaust_velocity
    assert exhausted.tolist() == [True, False, True]
    assert burn[0] == pytest.approx(1.0)
    assert burn[1] == pytest.approx(6 * 2880.0 * 0.2 / p.exhaust_velocity)
    assert burn[2] == 0.0


def _old_euler_trig(c):
    """euler_trig_from_dcm before the pitch +-90 deg fix: the values the committed policies saw."""
    sin_t = np.clip(-c[:, 0, 2], -1.0, 1.0)
    cos_t = np.sqrt(1.0 - sin_t * sin_t)
    inv = 1.0 / np.maximum(cos_t, 1e-12)
    sin = np.stack([c[:, 1, 2] * inv, sin_t, c[:, 0, 1] * inv], axis=-1)
    return sin, np.stack([c[:, 2, 2] * inv, cos_t, c[:, 0, 0] * inv], axis=-1)


def _cx_cy_cz(phi, sin_t, cos_t, psi):
    """Cx(phi) Cy(theta) Cz(psi) (N, 3, 3) with theta given by its exact sine and cosine."""
    n = len(phi)
    cx, cy, cz = (np.zeros((n, 3, 3)) for _ in range(3))
    cx[:, 0, 0] = cy[:, 1, 1] = cz[:, 2, 2] = 1.0
    cx[:, 1, 1] = cx[:, 2, 2] = np.cos(phi)
    cx[:, 1, 2], cx[:, 2, 1] = np.sin(phi), -np.sin(phi)
    cy[:, 0, 0] = cy[:, 2, 2] = cos_t
    cy[:, 0, 2], cy[:, 2, 0] = -sin_t, sin_t
    cz[:, 0, 0] = cz[:, 1, 1] = np.cos(psi)
    cz[:, 0, 1], cz[:, 1, 0] = np.sin(psi), -np.sin(psi)
    return cx @ cy @ cz


def test_euler_trig_stays_in_range_at_pitch_90():
    """At and near theta = +-90 deg every sine and cosine is finite, in [-1, 1], sin^2 + cos^2 = 1,
    and the angles they give rebuild C_e^b (phi and psi alone are undefined there, phi -+ psi is not).
    Dividing C23, C33, C12, C11 by sqrt(1 - C13^2) gave values up to ~1e4 here."""
    rng = np.random.default_rng(7)
    mats = []
    for sign in (1.0, -1.0):
        for delta in (0.0, 1e-16, 1e-14, 1e-12, 1e-10, 1e-9, 1e-8, 1e-7, 1e-6, 1e-4, 1e-2, 0.09, 0.11):
            phi, psi = rng.uniform(-np.pi, np.pi, size=(2, 200))
            mats.append(dcm_earth_to_body(quat_from_euler(phi, np.full(200, sign * (np.pi / 2 - delta)), psi)))
        phi, psi = rng.uniform(-np.pi, np.pi, size=(2, 50))
        mats.append(_cx_cy_cz(phi, np.full(50, sign), np.zeros(50), psi))  # exactly +-90 deg
    c = np.concatenate(mats)
    sin, cos = euler_trig_from_dcm(c)
    assert np.isfinite(sin).all() and np.isfinite(cos).all()
    assert np.abs(sin).max() <= 1.0 and np.abs(cos).max() <= 1.0
    np.testing.assert_allclose(sin**2 + cos**2, 1.0, atol=1e-12)
    assert (cos[:, 1] >= 0.0).all()
    np.testing.assert_allclose(sin[:, 1], -c[:, 0, 2], atol=1e-15)
    phi, psi = np.arctan2(sin[:, 0], cos[:, 0]), np.arctan2(sin[:, 2], cos[:, 2])
    np.testing.assert_allclose(_cx_cy_cz(phi, sin[:, 1], cos[:, 1], psi), c, atol=1e-7)


def test_euler_trig_is_the_old_formula_bit_for_bit_at_ordinary_attitudes():
    """Away from pitch +-90 deg (|theta| < 84 deg) the values are the old ones, bit for bit, so the
    committed policies see the same observations; they are the sines and cosines of euler_from_dcm."""
    rng = np.random.default_rng(8)
    n = 20000
    roll_pitch = np.deg2rad(rng.uniform(-84.0, 84.0, size=(2, n)))
    psi = rng.uniform(-np.pi, np.pi, n)
    c = dcm_earth_to_body(quat_from_euler(roll_pitch[0], roll_pitch[1], psi))
    sin, cos = euler_trig_from_dcm(c)
    old_sin, old_cos = _old_euler_trig(c)
    np.testing.assert_array_equal(sin, old_sin)
    np.testing.assert_array_equal(cos, old_cos)
    np.testing.assert_allclose(sin**2 + cos**2, 1.0, atol=1e-12)
    small = np.abs(roll_pitch[1]) < np.deg2rad(60.0)
    euler = euler_from_dcm(c[small])
    np.testing.assert_allclose(sin[small], np.sin(euler), atol=1e-13)
    np.testing.assert_allclose(cos[small], np.cos(euler), atol=1e-13)


def test_lander_out_of_fuel_ends_that_step_as_out_of_fuel_and_restarts(calm):
    """The period that empties the tank is flown at the scaled thrust, ends the episode as
    out_of_fuel (charged eta) and the lander restarts in the same step; the others fly on."""
    env = VectorLanderEnv(2, calm)
    env.reset(seed=3)
    p = env.params
    env.state[0, 13] = p.dry_mass + 0.5  # a full-thrust period burns 1.57 kg
    _, _, terminated, truncated, info = env.step(np.ones((2, 6)))
    assert terminated.tolist() == [True, False] and not truncated.any()
    assert info["outcome"].tolist() == [Outcome.OUT_OF_FUEL, Outcome.RUNNING]
    assert info["fuel_used"][0] == pytest.approx(calm.lander.fuel_mass)
    assert info["mass_rate"][0] * calm.sim.dt == pytest.approx(0.5)
    assert info["mass_rate"][1] == pytest.approx(6 * calm.lander.t_max / p.exhaust_velocity)
    assert info["reward_terms"]["crash"].tolist() == [calm.reward.crash, 0.0]
    assert env.state[0, 13] == calm.lander.wet_mass and env.time[0] == 0.0  # a fresh lander
    assert env.time[1] == pytest.approx(calm.sim.dt)
