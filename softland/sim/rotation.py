"""Attitude kinematics: quaternions (scalar first), direction cosines and Euler angles.

Conventions (Eq. 5): C_e^b = Cx(phi) Cy(theta) Cz(psi) maps surface-frame vectors
into the body frame; C_b^e = (C_e^b)^T. The quaternion Q = (q0, q1, q2, q3)
rotates body vectors into the surface frame, v_e = Q v_b Q*, and evolves as
Q' = 1/2 Q (0, omega_b). All functions take a leading batch axis.
"""

from __future__ import annotations

import numpy as np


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


def dcm_earth_to_body(q: np.ndarray) -> np.ndarray:
    """C_e^b (N, 3, 3) from quaternions (N, 4)."""
    q0, q1, q2, q3 = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    return np.stack(
        [
            np.stack([q0 * q0 + q1 * q1 - q2 * q2 - q3 * q3, 2 * (q1 * q2 + q0 * q3), 2 * (q1 * q3 - q0 * q2)], -1),
            np.stack([2 * (q1 * q2 - q0 * q3), q0 * q0 - q1 * q1 + q2 * q2 - q3 * q3, 2 * (q2 * q3 + q0 * q1)], -1),
            np.stack([2 * (q1 * q3 + q0 * q2), 2 * (q2 * q3 - q0 * q1), q0 * q0 - q1 * q1 - q2 * q2 + q3 * q3], -1),
        ],
        axis=-2,
    )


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


def rotate_body_to_earth(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """C_b^e v for quaternions (N, 4) and body vectors (N, 3)."""
    return np.einsum("nji,nj->ni", dcm_earth_to_body(q), v)


def rotate_earth_to_body(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """C_e^b v for quaternions (N, 4) and surface-frame vectors (N, 3)."""
    return np.einsum("nij,nj->ni", dcm_earth_to_body(q), v)


def euler_from_dcm(c: np.ndarray) -> np.ndarray:
    """Euler angles (N, 3) of Eq. (5) from C_e^b (N, 3, 3)."""
    return np.stack(
        [np.arctan2(c[:, 1, 2], c[:, 2, 2]), -np.arcsin(np.clip(c[:, 0, 2], -1.0, 1.0)), np.arctan2(c[:, 0, 1], c[:, 0, 0])],
        axis=-1,
    )
