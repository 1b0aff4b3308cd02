"""Attitude kinematics: quaternions (scalar first), direction cosines and Euler angles.

Conventions (Eq. 5): C_e^b = Cx(phi) Cy(theta) Cz(psi) maps surface-frame vectors
into the body frame; C_b^e = (C_e^b)^T. The quaternion Q = (q0, q1, q2, q3)
rotates body vectors into the surface frame, v_e = Q v_b Q*, and evolves as
Q' = 1/2 Q (0, omega_b). All batch functions take a leading batch axis.

Every function works element by element (no BLAS product): a lander's numbers are then the
same whatever the batch size and whichever OpenBLAS kernel the CPU gets (docs/reproducibility.md),
and the same as the compiled step's (softland.env.kernel), which evaluates the same formulas.
"""

from __future__ import annotations

import numpy as np


def quat_multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product a b of quaternions (..., 4), scalar first."""
    a0, a1, a2, a3 = np.moveaxis(np.asarray(a, dtype=float), -1, 0)
    b0, b1, b2, b3 = np.moveaxis(np.asarray(b, dtype=float), -1, 0)
    return np.stack(
        [
            a0 * b0 - a1 * b1 - a2 * b2 - a3 * b3,
            a0 * b1 + a1 * b0 + a2 * b3 - a3 * b2,
            a0 * b2 - a1 * b3 + a2 * b0 + a3 * b1,
            a0 * b3 + a1 * b2 - a2 * b1 + a3 * b0,
        ],
        axis=-1,
    )


def dcm_single(q: np.ndarray) -> np.ndarray:
    """C_e^b (3, 3) of one quaternion (4,), the textbook formula."""
    q0, q1, q2, q3 = q
    return np.array(
        [
            [q0 * q0 + q1 * q1 - q2 * q2 - q3 * q3, 2 * (q1 * q2 + q0 * q3), 2 * (q1 * q3 - q0 * q2)],
            [2 * (q1 * q2 - q0 * q3), q0 * q0 - q1 * q1 + q2 * q2 - q3 * q3, 2 * (q2 * q3 + q0 * q1)],
            [2 * (q1 * q3 + q0 * q2), 2 * (q2 * q3 - q0 * q1), q0 * q0 - q1 * q1 - q2 * q2 + q3 * q3],
        ]
    )


def dcm_earth_to_body(q: np.ndarray) -> np.ndarray:
    """C_e^b (N, 3, 3) from quaternions (N, 4): :func:`dcm_single`'s formula, element by element."""
    q0, q1, q2, q3 = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    c = np.empty((q.shape[0], 3, 3))
    c[:, 0, 0] = q0 * q0 + q1 * q1 - q2 * q2 - q3 * q3
    c[:, 0, 1] = 2 * (q1 * q2 + q0 * q3)
    c[:, 0, 2] = 2 * (q1 * q3 - q0 * q2)
    c[:, 1, 0] = 2 * (q1 * q2 - q0 * q3)
    c[:, 1, 1] = q0 * q0 - q1 * q1 + q2 * q2 - q3 * q3
    c[:, 1, 2] = 2 * (q2 * q3 + q0 * q1)
    c[:, 2, 0] = 2 * (q1 * q3 + q0 * q2)
    c[:, 2, 1] = 2 * (q2 * q3 - q0 * q1)
    c[:, 2, 2] = q0 * q0 - q1 * q1 - q2 * q2 + q3 * q3
    return c


def quat_from_euler(phi: np.ndarray, theta: np.ndarray, psi: np.ndarray) -> np.ndarray:
    """Quaternion (N, 4) of the 3-2-1 (psi, theta, phi) sequence of Eq. (5)."""
    cf, sf = np.cos(phi / 2), np.sin(phi / 2)
    ct, st = np.cos(theta / 2), np.sin(theta / 2)
    cp, sp = np.cos(psi / 2), np.sin(psi / 2)
    return np.stack(
        [
            cf * ct * cp + sf * st * sp,
            sf * ct * cp - cf * st * sp,
            cf * st * cp + sf * ct * sp,
            cf * ct * sp - sf * st * cp,
        ],
        axis=-1,
    )


def euler_from_dcm(c: np.ndarray) -> np.ndarray:
    """Euler angles (phi, theta, psi) (N, 3) of Eq. (5) from C_e^b (N, 3, 3)."""
    return np.stack(
        [
            np.arctan2(c[:, 1, 2], c[:, 2, 2]),
            -np.arcsin(np.clip(c[:, 0, 2], -1.0, 1.0)),
            np.arctan2(c[:, 0, 1], c[:, 0, 0]),
        ],
        axis=-1,
    )


# Below this cos(theta) (|theta| > 84.3 deg) 1 - C13^2 cancels and dividing by cos(theta)
# blows up, so euler_trig_from_dcm normalises each pair of entries by its hypot instead.
TRIG_SWITCH_COS = 0.1
GIMBAL_LOCK_COS = 1e-8  # below this cos(theta), phi and psi are not separable in float64


def _unit(y: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(sin, cos) of atan2(y, x): (y, x) / hypot(y, x); (0, 1) where y = x = 0 (gimbal lock)."""
    h = np.hypot(y, x)
    zero = h == 0.0
    h = np.where(zero, 1.0, h)
    return np.clip(y / h, -1.0, 1.0), np.where(zero, 1.0, np.clip(x / h, -1.0, 1.0))


def euler_trig_from_dcm(c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(sin, cos) of (phi, theta, psi), each (N, 3), straight from C_e^b without inverse trig.

    C13 = -sin(theta); C23 = sin(phi) cos(theta), C33 = cos(phi) cos(theta);
    C12 = sin(psi) cos(theta), C11 = cos(psi) cos(theta); cos(theta) >= 0 on Eq. (5)'s range.
    Every value lies in [-1, 1] at every attitude, pitch +-90 deg included: where
    cos(theta) >= 0.1 the entries are divided by cos(theta) = sqrt(1 - C13^2) (the values the
    committed policies were trained with, bit for bit), nearer +-90 deg each pair is
    normalised by its own length, (C23, C33), (C12, C11) and (-C13, hypot(C23, C33)).
    Within 1e-8 of gimbal lock only phi -+ psi is defined: there psi = 0 and phi comes from
    C22 = cos(phi), C32 = -sin(phi), which hold for any theta when psi = 0.
    """
    sin_t = np.clip(-c[:, 0, 2], -1.0, 1.0)
    cos_t = np.sqrt(1.0 - sin_t * sin_t)
    inv = 1.0 / np.maximum(cos_t, TRIG_SWITCH_COS)
    sin = np.stack([c[:, 1, 2] * inv, sin_t, c[:, 0, 1] * inv], axis=-1)
    cos = np.stack([c[:, 2, 2] * inv, cos_t, c[:, 0, 0] * inv], axis=-1)
    np.clip(sin, -1.0, 1.0, out=sin)  # rounding can put C23 / cos(theta) and the like an ulp past 1
    np.clip(cos, -1.0, 1.0, out=cos)
    near = cos_t < TRIG_SWITCH_COS
    if near.any():
        cn = c[near]
        s_phi, c_phi = _unit(cn[:, 1, 2], cn[:, 2, 2])
        s_psi, c_psi = _unit(cn[:, 0, 1], cn[:, 0, 0])
        s_t, c_t = _unit(-cn[:, 0, 2], np.hypot(cn[:, 1, 2], cn[:, 2, 2]))
        lock = (np.hypot(cn[:, 1, 2], cn[:, 2, 2]) < GIMBAL_LOCK_COS) | (np.hypot(cn[:, 0, 1], cn[:, 0, 0]) < GIMBAL_LOCK_COS)
        if lock.any():
            s_lock, c_lock = _unit(-cn[:, 2, 1], cn[:, 1, 1])
            s_phi, c_phi = np.where(lock, s_lock, s_phi), np.where(lock, c_lock, c_phi)
            s_psi, c_psi = np.where(lock, 0.0, s_psi), np.where(lock, 1.0, c_psi)
        sin[near] = np.stack([s_phi, s_t, s_psi], axis=-1)
        cos[near] = np.stack([c_phi, c_t, c_psi], axis=-1)
    return sin, cos


def euler_from_quat(q: np.ndarray) -> np.ndarray:
    """Euler angles (phi, theta, psi) (N, 3) of Eq. (5) from quaternions (N, 4)."""
    return euler_from_dcm(dcm_earth_to_body(q))


def euler_rates(euler: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """Eq. (7): (phi', theta', psi') from Euler angles and body rates (p, q, r)."""
    phi, theta = euler[..., 0], euler[..., 1]
    p, q, r = omega[..., 0], omega[..., 1], omega[..., 2]
    s, c = np.sin(phi), np.cos(phi)
    qs_rc = q * s + r * c
    return np.stack([p + np.tan(theta) * qs_rc, q * c - r * s, qs_rc / np.cos(theta)], axis=-1)

