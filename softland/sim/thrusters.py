"""Thruster geometry (Section 2.1, Fig. 2): force and torque matrices from positions and directions.

Thruster i sits at azimuth a_i on a regular hexagon of radius L in the body x-y
plane and pushes along d_i = (sin(phi) cos(a_i), sin(phi) sin(a_i), cos(phi)),
canted by phi from +z_b. Then T_b = F T (Eq. 2, with +cos(phi) in the axial row:
the paper's -cos(phi) would push a z-up lander down) and M_b = G T with
G_i = p_i x d_i, which reproduces Eq. (3) exactly.
"""

from __future__ import annotations

import numpy as np

from softland.scenario import LanderConfig


def thruster_positions(cfg: LanderConfig) -> np.ndarray:
    """Thruster positions p_i (6, 3) in the body frame, m."""
    a = np.deg2rad(np.asarray(cfg.azimuths_deg, dtype=float))
    return cfg.arm * np.stack([np.cos(a), np.sin(a), np.zeros_like(a)], axis=-1)


def thruster_directions(cfg: LanderConfig) -> np.ndarray:
    """Unit force directions d_i (6, 3) in the body frame."""
    a = np.deg2rad(np.asarray(cfg.azimuths_deg, dtype=float))
    cant = np.deg2rad(cfg.cant_deg)
    return np.stack([np.sin(cant) * np.cos(a), np.sin(cant) * np.sin(a), np.full_like(a, np.cos(cant))], axis=-1)


def force_matrix(cfg: LanderConfig) -> np.ndarray:
    """F (3, 6) with T_b = F @ T (Eq. 2, axial sign corrected)."""
    return thruster_directions(cfg).T.copy()


def torque_matrix(cfg: LanderConfig) -> np.ndarray:
    """G (3, 6) with M_b = G @ T (Eq. 3): column i is p_i x d_i."""
    return np.cross(thruster_positions(cfg), thruster_directions(cfg)).T.copy()


def thrust_from_action(action: np.ndarray, cfg: LanderConfig) -> np.ndarray:
    """Eq. (39): T_i = (T_max - T_min)/2 a_i + (T_max + T_min)/2 for a in [-1, 1]."""
    return 0.5 * (cfg.t_max - cfg.t_min) * action + 0.5 * (cfg.t_max + cfg.t_min)


def action_from_thrust(thrust: np.ndarray, cfg: LanderConfig) -> np.ndarray:
    """Inverse of Eq. (39)."""
    return (2.0 * thrust - (cfg.t_max + cfg.t_min)) / (cfg.t_max - cfg.t_min)


def rcs_couple(action: np.ndarray, cfg: LanderConfig) -> tuple[np.ndarray, np.ndarray]:
    """The RCS's yaw torque (N,), N m, and its propellant flow (N,), kg/s, for its action (N,) in [-1, 1]:
    two jets of |torque| / (2 arm) each at ``rcs.isp``."""
    torque = action * cfg.rcs.yaw_torque_nm
    return torque, np.abs(torque) / (cfg.rcs.arm * cfg.rcs.isp * cfg.g0)
