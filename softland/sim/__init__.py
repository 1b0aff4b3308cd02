"""Batched 6-DOF lander physics: pure functions of (state, thrust, params)."""

from softland.sim.dynamics import STATE_DIM, LanderParams, make_params, rk4_step, state_derivative
from softland.sim.thrusters import force_matrix, thrust_from_action, torque_matrix

__all__ = [
    "STATE_DIM",
    "LanderParams",
    "make_params",
    "rk4_step",
    "state_derivative",
    "force_matrix",
    "torque_matrix",
    "thrust_from_action",
]
