"""The env's step, written once: Eq. (39) and the fuel limit, the wind, RK4 on Eqs. (4)-(9), the
reference, Eq. (38) (of the true state and of the state the navigation reports), Eqs. (30) and (33)
and the reward terms, as one loop over landers.

numba (the ``fast`` extra) compiles the loop (``sim.kernel: numba``); without it the same functions
run in the interpreter (``sim.kernel: python``): about five times slower at one lander, and
tens of times slower at a thousand (docs/benchmarks.md, "One step, written once"). The two
agree to rounding (docs/reproducibility.md). The array functions of :mod:`softland.sim` are the
physics' other writing, for the controllers and the planner, and ``tests/oracle.py`` composes them
into the step's NumPy oracle: ``tests/test_kernel.py`` steps both from the same states, over every
scenario option, and requires them to agree to rounding.
"""

from __future__ import annotations

import math
import types

import numpy as np

from softland.env.outcome import Ending, Outcome
from softland.env.reference import PlanReference
from softland.env.reward import REWARD_TERMS
from softland.scenario import ScenarioConfig
from softland.sim.rotation import GIMBAL_LOCK_COS, TRIG_SWITCH_COS

try:
    import numba
except ImportError:  # the fast extra is optional
    numba = None

AVAILABLE = numba is not None  # the loop compiled; else interpreted

# which way each episode ended, as _ending names it: the code of each in the constants' OUTCOME slots
_RUNNING, _LANDED, _HARD_LANDING, _ATTITUDE_CRASH, _OUT_OF_FUEL = range(5)
_ENDINGS = (Outcome.RUNNING, Outcome.LANDED, Outcome.HARD_LANDING, Outcome.ATTITUDE_CRASH, Outcome.OUT_OF_FUEL)
# the reference's modes, as ReferenceConfig.mode
REFERENCE_MODES = {"guidance": 0, "constant": 1, "optimal": 2}

# the constants vector: slot names and widths, in order (see kernel_constants)
_SLOTS = (("DT", 1), ("SUBSTEPS", 1), ("GRAVITY", 1), ("FUEL", 1), ("TMIN", 1), ("TMAX", 1), ("WIND", 1), ("REF_MODE", 1),
          ("KV1", 1), ("KV2", 1), ("H1", 1), ("R1", 3), ("R2", 3), ("VCONST", 3),
          ("PLAN_DESCENT", 1), ("PLAN_GAIN", 1), ("OBS_POS", 1), ("POS_SCALE", 1), ("OBS_MASS", 1), ("OBS_STOP", 1), ("OBS_PLAN", 1),
          ("PLAN_SCALE", 1),
          ("TD_SPEED", 1), ("COS_TD_ATT", 1), ("TD_RATE", 1), ("COS_TD_YAW", 1), ("COS_CRASH", 1), ("REWARD", len(REWARD_TERMS)),
          ("NOISE_PCT", 1), ("STUCK", 1), ("NAV", 4), ("RCS_TORQUE", 1), ("RCS_FLOW", 1),
          # values of other modules: the compiled loop reads them here, not as globals frozen into numba's cache
          ("TRIG_SWITCH", 1), ("GIMBAL_LOCK", 1), ("OUTCOME", len(_ENDINGS)))
_offsets = np.cumsum([0] + [w for _, w in _SLOTS])
(C_DT, C_SUBSTEPS, C_GRAVITY, C_FUEL, C_TMIN, C_TMAX, C_WIND, C_REF_MODE, C_KV1, C_KV2, C_H1, C_R1, C_R2,
 C_VCONST, C_PLAN_DESCENT, C_PLAN_GAIN, C_OBS_POS, C_POS_SCALE, C_OBS_MASS, C_OBS_STOP, C_OBS_PLAN, C_PLAN_SCALE, C_TD_SPEED, C_COS_TD_ATT, C_TD_RATE,
 C_COS_TD_YAW, C_COS_CRASH, C_REWARD, C_NOISE_PCT, C_STUCK, C_NAV, C_RCS_TORQUE, C_RCS_FLOW,
 C_TRIG_SWITCH, C_GIMBAL_LOCK, C_OUTCOME) = (int(o) for o in _offsets[:-1])
N_CONSTANTS = int(_offsets[-1])


def kernel_constants(scenario: ScenarioConfig, params, plan_descent: float = 0.0) -> np.ndarray:
    """Every scalar the step needs, in the slots above (the lander's own parameters travel as
    arrays, see :func:`lander_arrays`); ``plan_descent``: the descent rate a plan goes on with
    past its end (the planner's -v_target z), unused by the other references."""
    s, lander, ref, obs, lim, rew = scenario.sim, scenario.lander, scenario.reference, scenario.observation, scenario.limits, scenario.reward
    c = np.zeros(N_CONSTANTS)
    c[C_DT], c[C_SUBSTEPS], c[C_GRAVITY] = s.dt, s.substeps, params.gravity
    c[C_FUEL], c[C_TMIN], c[C_TMAX] = lander.fuel_mass, lander.t_min, lander.t_max
    c[C_WIND] = scenario.wind.enabled
    c[C_REF_MODE], c[C_KV1], c[C_KV2], c[C_H1] = REFERENCE_MODES[ref.mode], ref.k_v1, ref.k_v2, ref.h1
    c[C_R1 : C_R1 + 3], c[C_R2 : C_R2 + 3], c[C_VCONST : C_VCONST + 3] = ref.r1, ref.r2, ref.velocity
    c[C_PLAN_DESCENT], c[C_PLAN_GAIN] = plan_descent, ref.plan_position_gain
    c[C_OBS_POS], c[C_POS_SCALE], c[C_OBS_MASS] = obs.position, obs.position_scale, obs.mass
    c[C_OBS_STOP], c[C_OBS_PLAN], c[C_PLAN_SCALE] = obs.stopping_speed, obs.plan, obs.plan_error_scale
    c[C_TD_SPEED], c[C_COS_TD_ATT], c[C_TD_RATE] = lim.touchdown_speed, np.cos(np.deg2rad(lim.touchdown_attitude_deg)), lim.touchdown_rate
    c[C_COS_TD_YAW] = -np.inf if lim.touchdown_yaw_deg is None else np.cos(np.deg2rad(lim.touchdown_yaw_deg))
    c[C_COS_CRASH] = np.cos(np.deg2rad(lim.crash_attitude_deg))
    c[C_REWARD : C_REWARD + len(REWARD_TERMS)] = [getattr(rew, k) for k in REWARD_TERMS]
    d = scenario.dispersions  # the per-lander parts come as arrays (softland.env.dispersions)
    c[C_NOISE_PCT], c[C_STUCK] = d.thrust_noise_pct, d.engine_out.mode == "stuck"
    n = d.nav_noise
    c[C_NAV : C_NAV + 4] = n.position_m, n.velocity_mps, np.deg2rad(n.attitude_deg), np.deg2rad(n.rate_dps)
    rcs = lander.rcs  # softland.sim.thrusters.rcs_couple: torque = a * yaw_torque_nm, flow = |torque| / (arm I_sp g0)
    c[C_RCS_TORQUE], c[C_RCS_FLOW] = rcs.yaw_torque_nm, 1.0 / (rcs.arm * rcs.isp * lander.g0) if rcs.enabled else 0.0
    c[C_TRIG_SWITCH], c[C_GIMBAL_LOCK] = TRIG_SWITCH_COS, GIMBAL_LOCK_COS
    c[C_OUTCOME : C_OUTCOME + len(_ENDINGS)] = [int(o) for o in _ENDINGS]
    return c


def lander_arrays(params, dispersed=None) -> tuple:
    """The step's per-lander arguments: of ``dispersed`` (softland.env.dispersions.Dispersed),
    or, without, the shared ``params`` with a batch axis of 1 and no gains, failure or noise."""
    if dispersed is None:
        lander = np.array([[*params.inertia_per_mass, params.exhaust_velocity, params.dry_mass]])
        return (params.force_matrix[None], params.torque_matrix[None], lander, np.ones((1, 6)), np.full(1, -1, dtype=np.int64),
                np.full(1, np.inf), np.full(1, np.nan), np.zeros((1, 1, 6), dtype=np.float32), np.zeros((1, 1, 12), dtype=np.float32))
    d, p = dispersed, dispersed.params
    lander = np.column_stack([p.inertia_per_mass, p.exhaust_velocity, p.dry_mass])
    none6, none12 = np.zeros((1, 1, 6), dtype=np.float32), np.zeros((1, 1, 12), dtype=np.float32)
    return (p.force_matrix, p.torque_matrix, lander, d.gain, d.failed, d.fail_time, d.stuck,
            none6 if d.thrust_noise is None else d.thrust_noise, none12 if d.nav_noise is None else d.nav_noise)


def _derivative(x, fb, mb, mass_rate, ext, gravity, kx, ky, kz, out):
    """ds/dt of one lander into ``out`` (14,): softland.sim.dynamics.state_derivative."""
    q0, q1, q2, q3 = x[6], x[7], x[8], x[9]
    p, q, r = x[10], x[11], x[12]
    tx = 2.0 * (q2 * fb[2] - q3 * fb[1])
    ty = 2.0 * (q3 * fb[0] - q1 * fb[2])
    tz = 2.0 * (q1 * fb[1] - q2 * fb[0])
    inv_m = 1.0 / x[13]
    out[0], out[1], out[2] = x[3], x[4], x[5]
    out[3] = (fb[0] + q0 * tx + q2 * tz - q3 * ty + ext[0]) * inv_m
    out[4] = (fb[1] + q0 * ty + q3 * tx - q1 * tz + ext[1]) * inv_m
    out[5] = (fb[2] + q0 * tz + q1 * ty - q2 * tx + ext[2]) * inv_m - gravity
    out[6] = -0.5 * (q1 * p + q2 * q + q3 * r)
    out[7] = 0.5 * (q0 * p + q2 * r - q3 * q)
    out[8] = 0.5 * (q0 * q + q3 * p - q1 * r)
    out[9] = 0.5 * (q0 * r + q1 * q - q2 * p)
    out[10] = mb[0] * inv_m / kx - q * r * ((kz - ky) / kx)
    out[11] = mb[1] * inv_m / ky - p * r * ((kx - kz) / ky)
    out[12] = mb[2] * inv_m / kz - p * q * ((ky - kx) / kz)
    out[13] = -mass_rate


def _unit(y, x):
    """(sin, cos) of atan2(y, x), (0, 1) at y = x = 0: softland.sim.rotation._unit."""
    h = math.hypot(y, x)
    if h == 0.0:
        return 0.0, 1.0
    return min(max(y / h, -1.0), 1.0), min(max(x / h, -1.0), 1.0)


def _euler_trig(cm, sin, cos, c):
    """softland.sim.rotation.euler_trig_from_dcm for one C_e^b (3, 3)."""
    sin_t = min(max(-cm[0, 2], -1.0), 1.0)
    cos_t = math.sqrt(1.0 - sin_t * sin_t)
    if cos_t >= c[C_TRIG_SWITCH]:
        inv = 1.0 / cos_t
        sin[0], sin[1], sin[2] = cm[1, 2] * inv, sin_t, cm[0, 1] * inv
        cos[0], cos[1], cos[2] = cm[2, 2] * inv, cos_t, cm[0, 0] * inv
        for j in range(3):
            sin[j] = min(max(sin[j], -1.0), 1.0)
            cos[j] = min(max(cos[j], -1.0), 1.0)
        return
    s_phi, c_phi = _unit(cm[1, 2], cm[2, 2])
    s_psi, c_psi = _unit(cm[0, 1], cm[0, 0])
    s_t, c_t = _unit(-cm[0, 2], math.hypot(cm[1, 2], cm[2, 2]))
    if math.hypot(cm[1, 2], cm[2, 2]) < c[C_GIMBAL_LOCK] or math.hypot(cm[0, 1], cm[0, 0]) < c[C_GIMBAL_LOCK]:
        s_phi, c_phi = _unit(-cm[2, 1], cm[1, 1])
        s_psi, c_psi = 0.0, 1.0
    sin[0], sin[1], sin[2] = s_phi, s_t, s_psi
    cos[0], cos[1], cos[2] = c_phi, c_t, c_psi


def _dcm(x, cm):
    """C_e^b of the quaternion x[6:10]: softland.sim.rotation.dcm_single."""
    q0, q1, q2, q3 = x[6], x[7], x[8], x[9]
    cm[0, 0] = q0 * q0 + q1 * q1 - q2 * q2 - q3 * q3
    cm[0, 1] = 2 * (q1 * q2 + q0 * q3)
    cm[0, 2] = 2 * (q1 * q3 - q0 * q2)
    cm[1, 0] = 2 * (q1 * q2 - q0 * q3)
    cm[1, 1] = q0 * q0 - q1 * q1 + q2 * q2 - q3 * q3
    cm[1, 2] = 2 * (q2 * q3 + q0 * q1)
    cm[2, 0] = 2 * (q1 * q3 + q0 * q2)
    cm[2, 1] = 2 * (q2 * q3 - q0 * q1)
    cm[2, 2] = q0 * q0 - q1 * q1 - q2 * q2 + q3 * q3


def _reference(x, t, i, c, plan_time, plan_r, plan_v, plan_u, r_ref, v_ref, u_ref):
    """v_ref of Eq. (31) or of the constant field; or (r_ref, v_ref, u_ref) of lander i's plan at time t,
    linear between its nodes, and past its end straight down at the plan's descent rate, thrust balancing gravity."""
    mode = c[C_REF_MODE]
    if mode == 1.0:
        for j in range(3):
            v_ref[j] = c[C_VCONST + j]
    elif mode == 0.0:
        if x[2] >= c[C_H1]:
            for j in range(3):
                v_ref[j] = (c[C_R1 + j] - x[j]) / c[C_KV1]
        else:
            for j in range(3):
                v_ref[j] = (c[C_R2 + j] - x[j]) / c[C_KV2]
    else:
        tf = plan_time[i]
        if t > tf or tf <= 0.0:
            r_ref[0], r_ref[1], r_ref[2] = 0.0, 0.0, -c[C_PLAN_DESCENT] * (t - tf)
            v_ref[0], v_ref[1], v_ref[2] = 0.0, 0.0, -c[C_PLAN_DESCENT]
            u_ref[0], u_ref[1], u_ref[2] = 0.0, 0.0, c[C_GRAVITY]
        else:
            k = plan_r.shape[1] - 1
            xs = min(max(t / (max(tf, 1e-9) / k), 0.0), float(k))
            n = min(int(xs), k - 1)
            f = xs - n
            for j in range(3):
                r_ref[j] = plan_r[i, n, j] * (1 - f) + plan_r[i, n + 1, j] * f
                v_ref[j] = plan_v[i, n, j] * (1 - f) + plan_v[i, n + 1, j] * f
                u_ref[j] = plan_u[i, n, j] * (1 - f) + plan_u[i, n + 1, j] * f


def _observation(x, t, i, c, plan_time, plan_r, plan_v, plan_u, dry, o, r_ref, v_ref, u_ref, v_err, cm, sin, cos):
    """Eq. (38) of state x into the frame o (the oracle's observe), lander i's plan where it has one; leaves the reference, C_e^b,
    the Euler sines and cosines and v - v_ref of x in the work arrays."""
    _reference(x, t, i, c, plan_time, plan_r, plan_v, plan_u, r_ref, v_ref, u_ref)
    if c[C_REF_MODE] == 2.0 and c[C_PLAN_GAIN] != 0.0:  # reference.plan_position_gain: the field about the plan
        v_ref[0] -= c[C_PLAN_GAIN] * (x[0] - r_ref[0])
        v_ref[1] -= c[C_PLAN_GAIN] * (x[1] - r_ref[1])
    _dcm(x, cm)
    _euler_trig(cm, sin, cos, c)
    for j in range(3):
        v_err[j] = x[3 + j] - v_ref[j]
    for j in range(3):
        o[j] = cm[j, 0] * v_err[0] + cm[j, 1] * v_err[1] + cm[j, 2] * v_err[2]
        o[3 + 2 * j] = sin[j]
        o[4 + 2 * j] = cos[j]
        o[9 + j] = x[10 + j]
    for j in range(4):
        o[12 + j] = x[6 + j]
    extra = 16
    if c[C_OBS_POS] != 0.0:
        for j in range(3):
            o[extra + j] = x[j] / c[C_POS_SCALE]
        extra += 3
    if c[C_OBS_MASS] != 0.0:
        o[extra] = (x[13] - dry) / c[C_FUEL]
        extra += 1
    if c[C_OBS_STOP] != 0.0:  # steep at the ground, where the height column alone resolves the last metres poorly
        o[extra] = math.sqrt(2.0 * c[C_GRAVITY] * max(x[2], 0.0)) / 10.0
        extra += 1
    if c[C_REF_MODE] == 2.0 and c[C_OBS_PLAN] != 0.0:
        for j in range(3):
            o[extra + j] = (x[j] - r_ref[j]) / c[C_PLAN_SCALE]
            o[extra + 3 + j] = (cm[j, 0] * u_ref[0] + cm[j, 1] * u_ref[1] + cm[j, 2] * u_ref[2]) / c[C_GRAVITY]


def _navigation(x, e, c, out):
    """The state the navigation reports of one lander x into out: noise row e (12,) on position, velocity,
    attitude (a small body-frame rotation, the exponential of the rotation vector) and rates; mass exact."""
    for j in range(14):
        out[j] = x[j]
    for j in range(3):
        out[j] += c[C_NAV] * e[j]
        out[3 + j] += c[C_NAV + 1] * e[3 + j]
        out[10 + j] += c[C_NAV + 3] * e[9 + j]
    h0, h1, h2 = 0.5 * c[C_NAV + 2] * e[6], 0.5 * c[C_NAV + 2] * e[7], 0.5 * c[C_NAV + 2] * e[8]
    angle = math.sqrt(h0 * h0 + h1 * h1 + h2 * h2)
    k = math.sin(angle) / angle if angle > 0.0 else 1.0
    b0, b1, b2, b3 = math.cos(angle), k * h0, k * h1, k * h2
    a0, a1, a2, a3 = x[6], x[7], x[8], x[9]
    q0 = a0 * b0 - a1 * b1 - a2 * b2 - a3 * b3
    q1 = a0 * b1 + a1 * b0 + a2 * b3 - a3 * b2
    q2 = a0 * b2 - a1 * b3 + a2 * b0 + a3 * b1
    q3 = a0 * b3 + a1 * b2 - a2 * b1 + a3 * b0
    norm = math.sqrt(q0 * q0 + q1 * q1 + q2 * q2 + q3 * q3)
    out[6], out[7], out[8], out[9] = q0 / norm, q1 / norm, q2 / norm, q3 / norm


def _thrust(action, i, p, t, c, gain, failed_thruster, fail_time, stuck, thrust_noise, noisy, thrust):
    """Lander i's thrusts into thrust[i]: Eq. (39), as given (the oracle's actual_thrust)."""
    for j in range(6):
        a = min(max(action[i, j], -1.0), 1.0)
        thrust[i, j] = (0.5 * (c[C_TMAX] - c[C_TMIN]) * a + 0.5 * (c[C_TMAX] + c[C_TMIN])) * gain[p, j]
    if noisy:
        k = min(int(round(t / c[C_DT])), thrust_noise.shape[1] - 1)
        for j in range(6):
            thrust[i, j] = thrust[i, j] * (1.0 + c[C_NOISE_PCT] / 100.0 * np.float64(thrust_noise[i, k, j]))
    for j in range(6):
        thrust[i, j] = max(thrust[i, j], 0.0)
    jf = failed_thruster[p]
    if jf >= 0 and t >= fail_time[p]:
        if c[C_STUCK] != 0.0:
            if math.isnan(stuck[p]):
                stuck[p] = thrust[i, jf]
            thrust[i, jf] = stuck[p]
        else:
            thrust[i, jf] = 0.0


def _fuel_limit(x, i, dt, exhaust, dry, thrust, rcs_flow):
    """softland.sim.dynamics.fuel_limited_thrust on thrust[i], the RCS's ``rcs_flow`` drawing from the
    same tank: (exhausted, the main thrusters' mass flow, the scale the RCS takes too)."""
    k = dt / exhaust
    burn = thrust[i, 0] * k
    for j in range(1, 6):
        burn = burn + thrust[i, j] * k
    burn = burn + rcs_flow * dt
    fuel_left = max(x[13] - dry, 0.0)
    exhausted = burn > fuel_left
    scale = 1.0
    if exhausted:
        scale = fuel_left / max(burn, 1e-300)
        for j in range(6):
            thrust[i, j] *= scale
    k = 1.0 / exhaust
    mdot = thrust[i, 0] * k
    for j in range(1, 6):
        mdot = mdot + thrust[i, j] * k
    return exhausted, mdot, scale


def _loads(i, p, t, c, force_m, torque_m, thrust, steady, amplitude, omega, phase, fb, mb, ext):
    """The body force and torque of thrust[i], and the wind of the oracle's wind_force at the
    period's start (float32 sine, as there)."""
    for d in range(3):
        fb[d] = 0.0
        mb[d] = 0.0
        for j in range(6):
            fb[d] += force_m[p, d, j] * thrust[i, j]
            mb[d] += torque_m[p, d, j] * thrust[i, j]
    ext[0], ext[1], ext[2] = 0.0, 0.0, 0.0
    if c[C_WIND] != 0.0:
        for d in range(2):
            g = 0.0
            for k in range(omega.shape[1]):
                g += amplitude[i, k, d] * np.sin(np.float32(omega[i, k] * t + phase[i, k, d]))
            ext[d] = steady[i, d] + g


def _rk4(x, fb, mb, mdot, ext, grav, kx, ky, kz, h, substeps, k1, k2, k3, k4, y):
    """softland.sim.dynamics.rk4_step over one control period, the quaternion renormalised after each substep."""
    for _ in range(substeps):
        _derivative(x, fb, mb, mdot, ext, grav, kx, ky, kz, k1)
        for j in range(14):
            y[j] = x[j] + (0.5 * h) * k1[j]
        _derivative(y, fb, mb, mdot, ext, grav, kx, ky, kz, k2)
        for j in range(14):
            y[j] = x[j] + (0.5 * h) * k2[j]
        _derivative(y, fb, mb, mdot, ext, grav, kx, ky, kz, k3)
        for j in range(14):
            y[j] = x[j] + h * k3[j]
        _derivative(y, fb, mb, mdot, ext, grav, kx, ky, kz, k4)
        for j in range(14):
            x[j] = x[j] + (h / 6.0) * (k1[j] + 2.0 * (k2[j] + k3[j]) + k4[j])
        norm = math.sqrt(x[6] * x[6] + x[7] * x[7] + x[8] * x[8] + x[9] * x[9])
        for j in range(6, 10):
            x[j] /= norm


def _ending(x, cos, exhausted, c):
    """Eqs. (30) and (33) (the oracle's classify): (which ending, as _RUNNING..., soft, failed,
    terminated, touched down, speed). The time limit is a layer after the step (softland.env.time_limit)."""
    touchdown = x[2] < 0.0
    sp = math.sqrt(x[3] * x[3] + x[4] * x[4] + x[5] * x[5])
    cos_tilt = min(cos[0], cos[1])
    rate = math.sqrt(x[10] * x[10] + x[11] * x[11] + x[12] * x[12])
    soft = touchdown and x[5] < 0.0 and sp < c[C_TD_SPEED] and cos_tilt > c[C_COS_TD_ATT] and rate < c[C_TD_RATE] and cos[2] > c[C_COS_TD_YAW]
    crash = (not touchdown) and cos_tilt < c[C_COS_CRASH]
    no_fuel = (not touchdown) and (not crash) and exhausted
    terminated = touchdown or crash or no_fuel
    code = _RUNNING
    if soft:
        code = _LANDED
    elif touchdown:
        code = _HARD_LANDING
    elif crash:
        code = _ATTITUDE_CRASH
    elif no_fuel:
        code = _OUT_OF_FUEL
    return code, soft, terminated and not soft, terminated, touchdown, sp


def _reward(x, i, c, soft, failed, touchdown, mdot, v_err, r_ref, terms):
    """Eqs. (30)-(36), the terms in REWARD_TERMS' order, into terms[i]; returns their sum."""
    r_err = 0.0
    if c[C_REF_MODE] == 2.0:
        e0, e1, e2 = x[0] - r_ref[0], x[1] - r_ref[1], x[2] - r_ref[2]
        r_err = math.sqrt(e0 * e0 + e1 * e1 + e2 * e2)
    w = math.sqrt(v_err[0] * v_err[0] + v_err[1] * v_err[1] + v_err[2] * v_err[2])
    terms[i, 0] = c[C_REWARD] * soft
    terms[i, 1] = c[C_REWARD + 1] * w
    terms[i, 2] = c[C_REWARD + 2] * failed
    terms[i, 3] = c[C_REWARD + 3] * mdot
    terms[i, 4] = c[C_REWARD + 4]
    terms[i, 5] = c[C_REWARD + 5] * r_err
    terms[i, 6] = c[C_REWARD + 6] * (math.hypot(x[0], x[1]) if touchdown else 0.0)
    total = 0.0
    for j in range(7):
        total += terms[i, j]
    return total


def _step(state, time, action, steady, amplitude, omega, phase, c, plan_time, plan_r, plan_v, plan_u,
          force_m, torque_m, lander, gain, failed_thruster, fail_time, stuck, thrust_noise,
          new_state, new_time, obs, thrust, terms, reward, outcome, flags, speed, mass_rate):
    """One control period for every lander; outputs into the arrays after ``thrust_noise``.

    The lander's own parameters come with a leading axis of N, or of 1 when the batch shares
    them: force_m, torque_m (., 3, 6); lander (., 5) = diag(I)/m (3), I_sp g0, dry mass;
    gain (., 6); failed_thruster (.,) (-1: none), fail_time, stuck (a stuck thruster's thrust, NaN until
    it fails; updated). thrust_noise (., T, 6): standard normals, used where c's NOISE_PCT is non-zero.
    flags[:, 0:3]: landed (Eq. 30), failed (charged eta), terminated. Returns -1, or the flat index of the first NaN/inf in ``action``
    (the outputs are then unfinished, ``stuck`` untouched)."""
    n_env, n_act = state.shape[0], action.shape[1]  # 7 actions: the six thrusters, then the RCS's yaw couple
    for i in range(n_env):
        for j in range(n_act):
            if not math.isfinite(action[i, j]):
                return i * n_act + j
    dt, substeps = c[C_DT], int(c[C_SUBSTEPS])
    noisy_thrust = c[C_NOISE_PCT] != 0.0
    x, k1, k2, k3, k4, y = np.empty(14), np.empty(14), np.empty(14), np.empty(14), np.empty(14), np.empty(14)
    fb, mb, ext = np.zeros(3), np.zeros(3), np.zeros(3)
    r_ref, v_ref, u_ref, v_err = np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3)
    cm, sin, cos = np.empty((3, 3)), np.empty(3), np.empty(3)
    for i in range(n_env):
        p = i if force_m.shape[0] > 1 else 0
        kx, ky, kz, exhaust, dry = lander[p, 0], lander[p, 1], lander[p, 2], lander[p, 3], lander[p, 4]
        for j in range(14):
            x[j] = state[i, j]
        t = time[i]
        _thrust(action, i, p, t, c, gain, failed_thruster, fail_time, stuck, thrust_noise, noisy_thrust, thrust)
        rcs_torque = min(max(action[i, 6], -1.0), 1.0) * c[C_RCS_TORQUE] if n_act > 6 else 0.0
        exhausted, mdot, scale = _fuel_limit(x, i, dt, exhaust, dry, thrust, abs(rcs_torque) * c[C_RCS_FLOW])
        _loads(i, p, t, c, force_m, torque_m, thrust, steady, amplitude, omega, phase, fb, mb, ext)
        if n_act > 6:  # the RCS's couple about the body z axis, scaled with the thrust where the fuel runs out
            rcs_torque = rcs_torque * scale
            mb[2] += rcs_torque
            mdot = mdot + abs(rcs_torque) * c[C_RCS_FLOW]
        _rk4(x, fb, mb, mdot, ext, c[C_GRAVITY], kx, ky, kz, dt / substeps, substeps, k1, k2, k3, k4, y)
        t = t + dt
        for j in range(14):
            new_state[i, j] = x[j]
        new_time[i] = t
        # Eq. (38) of the true state: its terms serve the ending and the reward (the navigation layer
        # gives the policy that of the state its navigation reports)
        _observation(x, t, i, c, plan_time, plan_r, plan_v, plan_u, dry, obs[i], r_ref, v_ref, u_ref, v_err, cm, sin, cos)
        code, soft, failed, terminated, touchdown, sp = _ending(x, cos, exhausted, c)
        outcome[i] = int(c[C_OUTCOME + code])
        flags[i, 0], flags[i, 1], flags[i, 2] = soft, failed, terminated
        speed[i] = sp
        mass_rate[i] = mdot
        reward[i] = _reward(x, i, c, soft, failed, touchdown, mdot, v_err, r_ref, terms)
    return -1


def _observe(state, time, rows, c, plan_time, plan_r, plan_v, plan_u, lander, nav_noise, obs):
    """Eq. (38) into obs[r] for lander rows[r], of the state its navigation reports at its time (a
    reset's first observation, and the navigation layer's); ``state`` and ``time``: those landers', in
    the order of ``rows``; the plans, parameters and noise: every lander's."""
    dt = c[C_DT]
    noisy_nav = c[C_NAV] != 0.0 or c[C_NAV + 1] != 0.0 or c[C_NAV + 2] != 0.0 or c[C_NAV + 3] != 0.0
    x, xo = np.empty(14), np.empty(14)
    r_ref, v_ref, u_ref, v_err = np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3)
    cm, sin, cos = np.empty((3, 3)), np.empty(3), np.empty(3)
    for r in range(rows.shape[0]):
        i = rows[r]
        p = i if lander.shape[0] > 1 else 0
        for j in range(14):
            x[j] = state[r, j]
        t = time[r]
        if noisy_nav:
            k = min(int(round(t / dt)), nav_noise.shape[1] - 1)
            _navigation(x, nav_noise[i, k], c, xo)
            for j in range(14):
                x[j] = xo[j]
        _observation(x, t, i, c, plan_time, plan_r, plan_v, plan_u, lander[p, 4], obs[r], r_ref, v_ref, u_ref, v_err, cm, sin, cos)


class KernelStep:
    """:meth:`softland.env.vector.VectorLanderEnv.step`'s arithmetic for a scenario, in one call of
    ``_step`` that also clips the action and finds NaN/inf in it; :meth:`observe` gives a reset's first
    observation through the same functions. ``kernel``: "numba" (:data:`COMPILED`) or "python"
    (:data:`INTERPRETED`)."""

    def __init__(self, scenario: ScenarioConfig, params, obs_dim: int, plan_descent: float, kernel: str):
        self.step_loop, self.observe_loop = COMPILED if kernel == "numba" else INTERPRETED
        self.constants = kernel_constants(scenario, params, plan_descent)
        self.params, self.shared_lander, self.obs_dim = params, lander_arrays(params), obs_dim
        self.writes_stuck = scenario.dispersions.engine_out.mode == "stuck"  # a failed thruster's held thrust
        self.no_plan = PlanReference(np.zeros(1), *(np.zeros((1, 2, 3)) for _ in range(3)))

    def __call__(self, state, time, action, wind, plan, dispersed):
        """(state, time, obs, reward, Ending, reward terms by name, mass flow, thrust) after one control
        period of ``action`` from ``state`` (N, 14) at ``time`` (N,), with each lander's ``wind``
        (:class:`~softland.env.wind.WindParams`), ``plan`` (:class:`~softland.env.reference.PlanReference`,
        or None) and ``dispersed`` (:class:`~softland.env.dispersions.Dispersed`, or None); None where
        ``action`` holds a NaN or inf (the outputs unfinished, nothing else changed)."""
        plan = self.no_plan if plan is None else plan
        # C-ordered in and out, whatever the env's layout: numba types one lander's (1, 14) state as C
        # and several landers' Fortran-ordered state as F, which would be two compilations of the step
        state, n = np.ascontiguousarray(state), state.shape[0]
        lander = self.shared_lander if dispersed is None else lander_arrays(self.params, dispersed)
        new_state, new_time = np.empty((n, state.shape[1])), np.empty(n)
        obs, thrust, terms = np.empty((n, self.obs_dim), dtype=np.float32), np.empty((n, 6)), np.empty((n, len(REWARD_TERMS)))
        reward, outcome, flags, speed, mass_rate = np.empty(n), np.empty(n, dtype=np.int8), np.empty((n, 3), dtype=bool), np.empty(n), np.empty(n)
        bad = self.step_loop(state, time, action, *wind, self.constants, *plan, *lander[:8],
                            new_state, new_time, obs, thrust, terms, reward, outcome, flags, speed, mass_rate)
        if bad >= 0:
            return None
        end = Ending(outcome, flags[:, 0], flags[:, 1], flags[:, 2], np.zeros(n, dtype=bool), speed)  # truncated: the time limit's layer
        return new_state, new_time, obs, reward, end, dict(zip(REWARD_TERMS, terms.T)), mass_rate, thrust

    def observe(self, state, time, rows, plan, dispersed) -> np.ndarray:
        """Eq. (38) (N', frame) float32 of landers ``rows`` (N',) of ``state`` at ``time``, as their
        navigation reports it; the memory columns zero (the memory layer fills them)."""
        plan = self.no_plan if plan is None else plan
        rows = np.asarray(rows, dtype=np.int64)
        lander = self.shared_lander if dispersed is None else lander_arrays(self.params, dispersed)
        obs = np.zeros((rows.shape[0], self.obs_dim), dtype=np.float32)
        self.observe_loop(np.ascontiguousarray(state[rows]), time[rows], rows, self.constants, *plan, lander[2], lander[8], obs)
        return obs


_PARTS = ("_derivative", "_unit", "_euler_trig", "_dcm", "_reference", "_observation", "_navigation", "_thrust", "_fuel_limit",
          "_loads", "_rk4", "_ending", "_reward")


def _interpreted() -> tuple:
    """(step, observe) as the interpreter runs them: the functions as written, each calling the others
    as written, whatever numba makes of this module's own names."""
    names = dict(globals())
    for name in (*_PARTS, "_step", "_observe"):
        f = names[name]
        names[name] = types.FunctionType(f.__code__, names, f.__name__, f.__defaults__, f.__closure__)
    return names["_step"], names["_observe"]


INTERPRETED = _interpreted()  # sim.kernel: python
if AVAILABLE:  # sim.kernel: numba
    # error_model numpy: a division by zero gives inf/nan as in the interpreter's NumPy floats, with no check per division
    _inline = {"inline": "always", "error_model": "numpy"}
    for _name in _PARTS:
        globals()[_name] = numba.njit(cache=True, **_inline)(globals()[_name])
    COMPILED = (numba.njit(cache=True, error_model="numpy")(_step), numba.njit(cache=True, error_model="numpy")(_observe))
else:
    COMPILED = None
