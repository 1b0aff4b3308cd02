"""The yaw torque a misaligned lander cannot cancel (softland.analysis.misalignment), by hand."""

import math

import numpy as np
import pytest

pytest.importorskip("cvxpy")

from softland.analysis.misalignment import least_final_yaw_rate, least_yaw_torque, uncancellable_yaw_torque, yaw_torque_range  # noqa: E402
from softland.env import dispersions as disp  # noqa: E402
from softland.scenario import DispersionConfig  # noqa: E402
from softland.sim.dynamics import make_params  # noqa: E402
from softland.sim.thrusters import force_matrix, thruster_directions, thruster_positions, torque_matrix  # noqa: E402


def _bounds(lander, n):
    return np.full((n, 6), lander.t_min), np.full((n, 6), lander.t_max)


def test_the_nominal_lander_has_no_yaw_torque_to_cancel(paper):
    lander = paper.lander
    F, G = force_matrix(lander)[None], torque_matrix(lander)[None]
    assert np.abs(G[0, 2]).max() < 1e-12  # radially canted: no yaw torque at all (Eq. 3)
    assert np.allclose(yaw_torque_range(F, G, *_bounds(lander, 1), axial=7000.0), 0.0, atol=1e-6)


def test_a_common_tangential_tilt_gives_the_hand_computed_yaw_torque(paper):
    """Every thruster tilted by delta towards the same tangent: c_i = arm sin(delta) for all i and
    F_z T = cos(delta) cos(cant) sum(T), so the yaw torque arm tan(delta) axial / cos(cant) is
    fixed by the axial force and nothing cancels it."""
    lander, delta = paper.lander, math.radians(0.5)
    a = np.deg2rad(np.asarray(lander.azimuths_deg, dtype=float))
    tangent = np.stack([-np.sin(a), np.cos(a), np.zeros(6)], axis=1)
    d = math.cos(delta) * thruster_directions(lander) + math.sin(delta) * tangent
    F, G = d.T[None], np.cross(thruster_positions(lander), d).T[None]
    axial = 7000.0
    want = lander.arm * math.tan(delta) * axial / math.cos(math.radians(lander.cant_deg))
    span = yaw_torque_range(F, G, *_bounds(lander, 1), axial=axial)
    np.testing.assert_allclose(span[0], [want, want], rtol=1e-5)
    assert least_yaw_torque(span)[0] == pytest.approx(want, rel=1e-5)
    # from rest, T seconds of it leave |r| = want T / I_z; a yaw rate against it can be stopped
    iz = 2000.0
    assert least_final_yaw_rate(span, np.zeros(1), 10.0, np.array([iz]))[0] == pytest.approx(want * 10.0 / iz, rel=1e-5)
    assert least_final_yaw_rate(span, np.array([-want * 10.0 / iz]), 10.0, np.array([iz]))[0] == pytest.approx(0.0, abs=1e-9)
    # a thrust the band cannot give balanced: NaN, not a number
    assert np.isnan(yaw_torque_range(F, G, *_bounds(lander, 1), axial=3000.0)).all()
    # what an RCS must give: the most of it, with every thruster at T_max, 6 arm sin(delta) T_max
    low, high = _bounds(lander, 1)
    assert uncancellable_yaw_torque(F, G, low, high)[0] == pytest.approx(6 * lander.arm * math.sin(delta) * lander.t_max, rel=1e-5)
    assert uncancellable_yaw_torque(force_matrix(lander)[None], torque_matrix(lander)[None], low, high)[0] == pytest.approx(0.0, abs=1e-6)


def test_opposite_tilts_cancel_and_random_tilts_mostly_do_not_near_t_min(paper):
    lander, n = paper.lander, 40
    nominal = make_params(paper)
    d = disp.dispersed(np.random.default_rng(0).random((n, disp.UNIFORMS)), DispersionConfig(misalignment_deg=0.5), paper, nominal)
    tau = least_yaw_torque(yaw_torque_range(d.params.force_matrix, d.params.torque_matrix, *_bounds(lander, n), axial=6000.0))
    assert np.isfinite(tau).all() and (tau > 0).mean() > 0.8  # near the least balanced thrust there is no room
    # tilts of opposite sense on opposite thrusters: the thrusts can trade yaw torque for nothing
    a = np.deg2rad(np.asarray(lander.azimuths_deg, dtype=float))
    tangent = np.stack([-np.sin(a), np.cos(a), np.zeros(6)], axis=1)
    sense = np.array([1, -1, 1, -1, 1, -1])[:, None]
    dd = math.cos(0.01) * thruster_directions(lander) + math.sin(0.01) * sense * tangent
    F, G = dd.T[None], np.cross(thruster_positions(lander), dd).T[None]
    span = yaw_torque_range(F, G, *_bounds(lander, 1), axial=9000.0)
    assert span[0, 0] < -1.0 and span[0, 1] > 1.0 and least_yaw_torque(span)[0] == 0.0


def test_the_shortest_soft_flight_coasts_then_brakes_as_a_fine_integration_does():
    from softland.analysis.misalignment import shortest_soft_flight

    h0, v0, a_lo, a_hi = 100.0, -10.0, -0.5, 5.0
    flight = shortest_soft_flight(np.array([h0]), np.array([v0]), np.array([a_lo]), np.array([a_hi]))[0]
    # by hand: the brake starts at h1 = (v0^2 - 2 a_lo h0) / 2 (a_hi - a_lo) = 200 / 11 m
    h1 = 200.0 / 11.0
    v1 = -math.sqrt(2 * a_hi * h1)
    assert flight == pytest.approx((v1 - v0) / a_lo - v1 / a_hi, rel=1e-12)
    # another method: coast until the braking distance reaches the altitude, brake until at rest
    h, v, t, dt = h0, v0, 0.0, 1e-4
    while v < 0.0:
        a = a_hi if v * v / (2 * a_hi) >= h else a_lo
        h, v, t = h + v * dt + 0.5 * a * dt * dt, v + a * dt, t + dt
    assert abs(h) < 0.01 and t == pytest.approx(flight, abs=1e-3)
    # too fast to stop braking now, and a coast that already stops above the ground: no soft flight
    assert np.isnan(shortest_soft_flight(np.array([100.0, 100.0]), np.array([-40.0, -5.0]), np.array([-0.5, 1.0]), np.array([5.0, 5.0]))).all()


def test_the_touchdown_yaw_rate_of_a_fixed_tilt_is_the_shortest_flights(paper):
    """A common tangential tilt: the yaw torque is fixed by the axial force (above), so over a
    flight of T it turns the lander by arm tan(delta) m (g T + descent speed) / (cos(cant) I_z),
    least for the shortest soft flight."""
    from softland.analysis.misalignment import least_touchdown_yaw_rate, shortest_soft_flight

    lander, delta, g = paper.lander, math.radians(0.5), paper.world.gravity
    a = np.deg2rad(np.asarray(lander.azimuths_deg, dtype=float))
    tangent = np.stack([-np.sin(a), np.cos(a), np.zeros(6)], axis=1)
    d = math.cos(delta) * thruster_directions(lander) + math.sin(delta) * tangent
    F, G = d.T[None], np.cross(thruster_positions(lander), d).T[None]
    m, iz, h0, v0 = np.array([lander.wet_mass]), np.array([2300.0]), np.array([300.0]), np.array([-20.0])
    low, high = _bounds(lander, 1)
    accel = [F[0, 2] @ t[0] / m - g for t in (low, high)]
    shortest = shortest_soft_flight(h0, v0, *accel)[0]
    assert 12.0 < shortest < 20.0  # the paper's lander: 15 s or so, not its 8 s free fall
    want = lander.arm * math.tan(delta) * m[0] * (g * shortest + 20.0) / (math.cos(math.radians(lander.cant_deg)) * iz[0])
    rate = least_touchdown_yaw_rate(F, G, low, high, m, iz, h0, v0, np.zeros(1), g)
    assert rate[0] == pytest.approx(want, rel=1e-4)
