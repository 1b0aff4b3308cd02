"""Guidance after a thruster failure: what a GNC stack switches to once it knows a thruster is out.

With a thruster off, the balanced band's floor outweighs the lander (docs/controllability.md):
upright, it can only brake. The recovery flies two phases against the braking curve of the
band's floor, ``w^2 - v_td^2 = 2 a_floor h`` (w the descent speed, h the height, a_floor the
floor's upright deceleration at the mass left when that braking ends). In :class:`RecoveryGains`' terms:

- **below the curve** (too slow for its height: even the floor would stop it above the ground)
  the thrust tilts by ``max_tilt_deg`` in a held heading, so less of the floor's force is
  vertical and the lander brakes less; the heading reverses when the horizontal velocity along
  it passes ``flip_speed``. Below ``upright_height`` it does not tilt to descend;
- **on or above the curve** it brakes upright at the constant deceleration that reaches the ground
  at ``touchdown_speed``, ``(w^2 - v_td^2) / 2h`` (kept inside the band by the allocation),
  and damps its horizontal velocity by small tilts.

Both read the true state and are told which thruster failed and when (:class:`~softland.env.truth.Truth`).
:class:`WithRecovery` hands any policy's landers to it from the control period their thruster is out:
that is what a row told of failed thrusters flies (:func:`recovering`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from softland.control.attitude import ThrustVectorControl
from softland.control.privileged import Privileged, act
from softland.env.truth import Truth
from softland.env.vector import VectorLanderEnv
from softland.sim.dynamics import MASS, POS, VEL


@dataclass(frozen=True)
class RecoveryGains:
    touchdown_speed: float = 1.0  # m/s, aimed at (the limit is 2)
    max_tilt_deg: float = 24.0  # tilt below the braking curve (attitude crash at 30)
    flip_speed: float = 10.0  # m/s of horizontal velocity along the tilt heading that reverses it
    upright_height: float = 10.0  # m: below it, no tilt descent
    velocity_gain: float = 0.5  # 1/s, horizontal velocity damping while braking
    braking_tilt_deg: float = 20.0  # tilt limit of that damping above 30 m, shrinking to 0 at the ground


class EngineOutRecovery:
    """``recovery.override(force (N, 3), truth) -> force``: the commanded thrust vectors (surface frame, N)
    with those of the landers whose thruster is out replaced by the recovery's. ``attitude``: the
    :class:`ThrustVectorControl` told of failures that will allocate them (its five-thruster allocation's band)."""

    def __init__(self, env: VectorLanderEnv, attitude: ThrustVectorControl, gains: RecoveryGains | None = None):
        if env.scenario.dispersions.engine_out.probability <= 0:
            raise ValueError("EngineOutRecovery needs a scenario whose dispersions.engine_out.probability > 0")
        if attitude.failure_alloc is None:
            raise ValueError("EngineOutRecovery needs a ThrustVectorControl told of failures (told_of_failures=True)")
        if env.scenario.dispersions.engine_out.mode != "off":
            raise ValueError(f"EngineOutRecovery needs dispersions.engine_out.mode 'off' (its band has the failed thruster at 0 N), "
                             f"got {env.scenario.dispersions.engine_out.mode!r}")
        self.gravity, self.gains = env.params.gravity, gains or RecoveryGains()
        self.floor = np.array([attitude.failure_alloc.band[j][0] for j in range(6)])  # least balanced axial force by failed thruster, N
        self.flow_per_axial = 1.0 / (env.params.exhaust_velocity * attitude.cos_cant)  # kg/s per N of axial force
        self.heading = np.full((env.num_envs, 2), np.nan)  # each lander's tilt heading (surface x, y), NaN until it tilts

    def floor_deceleration(self, floor: np.ndarray, m: np.ndarray, w: np.ndarray, dry: np.ndarray) -> np.ndarray:
        """The least upright deceleration at the end of a braking from descent speed ``w``: the band's
        floor against the mass left then (burning lightens the lander, so the floor brakes harder)."""
        g = self.gravity
        a_now = np.maximum(floor / m - g, 0.05)
        t_brake = np.maximum(w - self.gains.touchdown_speed, 0.0) / a_now
        m_end = np.maximum(m - floor * self.flow_per_axial * t_brake, dry)
        return floor / m_end - g

    def force(self, rows: np.ndarray, truth: Truth) -> np.ndarray:
        s, g = truth.state[rows], self.gravity
        m, h, v = s[:, MASS], np.maximum(s[:, POS][:, 2], 0.5), s[:, VEL]
        floor = self.floor[truth.dispersed.failed[rows]]
        w, vt, k = -v[:, 2], self.gains.touchdown_speed, self.gains
        energy = w * np.abs(w) - vt * vt
        # the floor would stop it above the ground; near the ground it stays upright for the touchdown
        dry = truth.dispersed.params.dry_mass[rows]
        below = (energy < 2.0 * self.floor_deceleration(floor, m, np.maximum(w, vt), dry) * h) & (h > k.upright_height)
        brake = np.maximum(energy / (2.0 * h), 0.0)  # constant deceleration to v_td at the ground
        v_h = v[:, :2]
        # braking: the vertical force for the deceleration, the horizontal velocity damped within a tilt that shrinks near the ground
        vertical = m * (g + brake)
        horizontal = -k.velocity_gain * m[:, None] * v_h
        limit = vertical * np.tan(np.deg2rad(k.braking_tilt_deg)) * np.minimum(1.0, h / 30.0)
        horizontal *= np.minimum(1.0, limit / np.maximum(np.linalg.norm(horizontal, axis=1), 1e-9))[:, None]
        # below the curve: the floor's force tilted by max_tilt in a fixed heading, so the attitude
        # holds still (a balanced pattern needs no torque); the heading reverses once the horizontal
        # velocity along it passes flip_speed, and the braking phase damps what is left
        heading = self.heading[rows]
        new = below & np.isnan(heading[:, 0])
        speed_h = np.linalg.norm(v_h, axis=1)
        heading[new] = np.where(speed_h[new, None] > 1e-3, -v_h[new] / np.maximum(speed_h[new], 1e-9)[:, None], np.array([1.0, 0.0]))
        flip = below & (np.einsum("ni,ni->n", np.nan_to_num(heading), v_h) > k.flip_speed)
        heading[flip] *= -1.0
        self.heading[rows] = heading
        direction = np.nan_to_num(heading)
        tilt = np.deg2rad(k.max_tilt_deg)
        out = np.empty((len(rows), 3))
        out[:, :2] = np.where(below[:, None], floor[:, None] * np.sin(tilt) * direction, horizontal)
        out[:, 2] = np.where(below, floor * np.cos(tilt), vertical)
        return out

    def override(self, force: np.ndarray, truth: Truth) -> np.ndarray:
        """Call it every control period: it also keeps each lander's tilt heading, forgotten where a new
        episode begins or the thruster is not out."""
        out = truth.thruster_out
        self.heading[~out | truth.episode_start] = np.nan
        down = np.flatnonzero(out)
        if down.size:
            force = force.copy()
            force[down] = self.force(down, truth)
        return force


class WithRecovery(Privileged):
    """``policy``'s action (a learned policy's, or a privileged controller's) until a lander's thruster
    is out, :class:`EngineOutRecovery`'s from then on, told which thruster and when: a nominal flight
    with a classical contingency mode."""

    def __init__(self, env: VectorLanderEnv, policy, gains: RecoveryGains | None = None):
        self.policy, self.gravity = policy, env.params.gravity
        self.attitude = ThrustVectorControl(env, told_of_failures=True)
        self.recovery = EngineOutRecovery(env, self.attitude, gains)

    def __call__(self, obs: np.ndarray, truth: Truth) -> np.ndarray:
        action = np.asarray(act(self.policy, obs, truth), dtype=np.float64)
        force = np.zeros((len(truth.time), 3))
        force[:, 2] = truth.state[:, MASS] * self.gravity
        force = self.recovery.override(force, truth)  # every period, so that it keeps its headings
        down = truth.thruster_out
        if down.any():
            action = action.copy()
            action[down] = self.attitude(force, truth)[down]
        return action

    def retire(self, mask: np.ndarray) -> None:
        """Passed on (:func:`softland.evaluate.run_episodes`): an optimiser stops solving for finished landers."""
        if hasattr(self.policy, "retire"):
            self.policy.retire(mask)


def recovering(make_policy):
    """A policy factory ``env -> policy`` (as :func:`softland.evaluate.run_episodes` takes) whose
    landers are handed to the recovery once their thruster is out: what a row told of failed thrusters flies."""

    def make(env: VectorLanderEnv):
        return WithRecovery(env, make_policy(env))

    return make
