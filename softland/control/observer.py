"""A classical controller with disturbance rejection: what a GNC engineer adds to the baseline
before a dispersed lander flies.

- **Braking guidance.** Coast, then brake along the curve ``w^2 = v_td^2 + 2 a_b h`` (w the descent
  speed, h the height) at a fixed share of the nominal lander's most upright deceleration: flights
  of about 20 s, half the Eq. (31) field's, so that a misaligned lander's yaw rate has less time to grow.
  Its feed-forward is the deceleration that takes the lander from where it is to v_td at the ground,
  ``(w|w| - v_td^2) / 2h``, at most a_b (none climbing): a lander below the curve brakes less, not a_b. Six thrusters at
  T_min out-lift a light lander, so one slowed too early cannot sink back: it stops above the ground and climbs.
  The horizontal velocity is steered towards the target within the time to go, no faster than a
  half-tilt deceleration can take out before touchdown.
- **A roll/pitch disturbance observer**: each period's torque the lander met but was not
  commanded, ``I dω/dt + ω × Iω - G T`` (Eq. 5 with the nominal torque matrix G of Eq. 3 and the
  thrusts that acted, which a delay of ``dispersions.delay_steps`` periods makes the ones sent that
  many periods earlier), low-passed over ``observer_time_s``; the attitude loop's torque is
  corrected by it. A centre-of-mass offset or a misalignment gives such a torque.
- **An acceleration observer**: each period's acceleration the lander met beyond gravity's and the one its
  thrusts were meant to give (Eq. 1 with the nominal force matrix and the mass the controller knows),
  low-passed over ``acceleration_observer_time_s``, taken out of the commanded force. A drawn wet mass, an
  I_sp or thrust bias, or wind gives such an acceleration.
- **Delay awareness**: besides pairing each period's motion with the command that acted in it, the
  attitude loop's bandwidth is lowered so that the delay costs it at most ``delay_phase`` of phase
  (1.5 rad/s, the baseline's, is unstable with two periods of delay).

Yaw: with an RCS (``lander.rcs``) the attitude loop damps the yaw rate through the couple and the
observer's yaw estimate is taken out too; without one, yaw is left alone. The nominal thrusters
give no yaw torque (Eq. 3); a misaligned lander's do, but it coasts with every thruster at the
floor T_min, where no thrust pattern is left to trade for yaw (a trim within the null space of the
axial force and the roll and pitch torques, with levers identified online, moved nothing on the
validation landers: docs/experiments-log.md). Like the baseline, it reads the true state
(:class:`~softland.env.truth.Truth`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from softland.config import ConfigError
from softland.control.attitude import ThrustVectorControl
from softland.control.privileged import Privileged
from softland.env.truth import Truth
from softland.env.vector import VectorLanderEnv
from softland.sim.dynamics import MASS, POS, QUAT, RATE, VEL
from softland.sim.rotation import dcm_earth_to_body
from softland.sim.thrusters import force_matrix, thrust_from_action


@dataclass(frozen=True)
class ObserverGains:
    braking_share: float = 0.6  # of the nominal lander's most upright deceleration at its wet mass
    touchdown_speed: float = 1.0  # m/s, aimed at (the limit is 2): 96 of 100 validation landers against 92 at 0.7 flown on navigation, delay 1
    velocity_gain: float = 1.0  # 1/s
    max_horizontal_speed: float = 5.0  # m/s, towards the target
    settle_s: float = 1.5  # s before touchdown with no horizontal velocity asked for
    max_tilt_deg: float = 8.0
    observer_time_s: float = 1.0
    acceleration_observer_time_s: float = 4.0
    attitude_bandwidth: float = 1.5  # rad/s, without delay
    attitude_damping: float = 1.0
    delay_phase: float = 0.4  # rad: the bandwidth is lowered to this over the actuation delay, where that is less


class DisturbanceObserver:
    """The torque (N, 3) each lander met beyond the one its thrusts were meant to give, low-passed:
    ``update(truth, thrust, rcs_torque)`` with the thrusts (and an RCS's yaw torque) that acted over
    the period that just ended."""

    def __init__(self, env: VectorLanderEnv, time_s: float):
        self.params, self.dt = env.params, env.scenario.sim.dt
        self.gain = min(1.0, self.dt / time_s)
        self.estimate = np.zeros((env.num_envs, 3))
        self.rate = np.zeros((env.num_envs, 3))  # each lander's body rates at the last call

    def update(self, truth: Truth, thrust: np.ndarray, rcs_torque: np.ndarray | float = 0.0) -> np.ndarray:
        w, m = truth.state[:, RATE], truth.state[:, MASS]
        inertia = m[:, None] * self.params.inertia_per_mass
        mid = 0.5 * (w + self.rate)
        gyro = np.cross(mid, inertia * mid)
        given = np.einsum("ij,nj->ni", self.params.torque_matrix, thrust)  # G T, Eq. (3)
        given[:, 2] += rcs_torque
        met = inertia * (w - self.rate) / self.dt + gyro - given
        self.estimate += self.gain * (met - self.estimate)
        start = truth.episode_start
        self.estimate[start] = 0.0
        self.rate = w.copy()
        return self.estimate


class AccelerationObserver:
    """The acceleration (N, 3), surface frame, each lander met beyond gravity's and its thrusts', low-passed:
    ``update(truth, thrust)`` with the thrusts that acted over the period that just ended."""

    def __init__(self, env: VectorLanderEnv, time_s: float):
        self.force_matrix, self.gravity, self.dt = force_matrix(env.scenario.lander), env.params.gravity, env.scenario.sim.dt
        self.gain = min(1.0, self.dt / time_s)
        self.estimate = np.zeros((env.num_envs, 3))
        self.velocity = np.zeros((env.num_envs, 3))  # each lander's velocity at the last call

    def update(self, truth: Truth, thrust: np.ndarray) -> np.ndarray:
        s = truth.state
        body = np.einsum("ij,nj->ni", self.force_matrix, thrust)  # T_b = F T, Eq. (2)
        given = np.einsum("nji,nj->ni", dcm_earth_to_body(s[:, QUAT]), body) / s[:, MASS][:, None]
        given[:, 2] -= self.gravity
        met = (s[:, VEL] - self.velocity) / self.dt - given
        self.estimate += self.gain * (met - self.estimate)
        self.estimate[truth.episode_start] = 0.0
        self.velocity = s[:, VEL].copy()
        return self.estimate


class ObserverController(Privileged):
    """``controller(obs, truth) -> action (N, 6)``, (N, 7) with an RCS: braking guidance and a
    disturbance observer around the baseline's thrust-vector attitude loop, aware of the actuation delay."""

    VERSION = 2  # of its flight for the same gains (2: the acceleration observer and feed-forward); records keep it

    def __init__(self, env: VectorLanderEnv, gains: ObserverGains | None = None):
        self.gains = k = gains or ObserverGains()
        lander, self.gravity, self.dt = env.scenario.lander, env.params.gravity, env.scenario.sim.dt
        self.lander = lander
        campaign = env.scenario.dispersions
        if campaign.drawn_delay:
            raise ConfigError("dispersions.delay_steps",
                              f"the observer pairs its rates with one known delay; got the range {list(campaign.delay_range)}")
        delay = campaign.delay_steps if campaign.active else 0
        self.bandwidth = min(k.attitude_bandwidth, k.delay_phase / (delay * self.dt)) if delay else k.attitude_bandwidth
        self.attitude = ThrustVectorControl(env, self.bandwidth, k.attitude_damping)
        most = 6.0 * lander.t_max * np.cos(np.deg2rad(lander.cant_deg)) / lander.wet_mass - self.gravity
        self.braking = k.braking_share * most  # a_b, m/s^2
        self.observer = DisturbanceObserver(env, k.observer_time_s)
        self.acceleration = AccelerationObserver(env, k.acceleration_observer_time_s)
        self.sent = np.zeros((env.num_envs, delay + 1, env.act_dim))  # the last actions sent, oldest first: [0] acted over the last period

    def guidance(self, truth: Truth) -> np.ndarray:
        """The commanded thrust vector (N, 3), surface frame."""
        k, s = self.gains, truth.state
        r, v, m = s[:, POS], s[:, VEL], s[:, MASS]
        h, w = np.maximum(r[:, 2], 0.0), -v[:, 2]
        w_ref = np.sqrt(k.touchdown_speed**2 + 2.0 * self.braking * h)
        # time to go: coast to the curve, then brake along it
        meet = np.clip((w * w - k.touchdown_speed**2) / (2.0 * self.braking), 0.0, h)
        t_go = np.maximum((h - meet) / np.maximum(w, 1.0) + (np.maximum(w, k.touchdown_speed) - k.touchdown_speed) / self.braking, 1.0)
        v_ref = np.empty_like(v)
        v_ref[:, :2] = -r[:, :2] / t_go[:, None]
        speed = np.linalg.norm(v_ref[:, :2], axis=1)
        stoppable = 0.5 * self.gravity * np.tan(np.deg2rad(k.max_tilt_deg)) * np.maximum(t_go - k.settle_s, 0.0)
        v_ref[:, :2] *= (np.minimum(np.minimum(k.max_horizontal_speed, stoppable) / np.maximum(speed, 1e-9), 1.0))[:, None]
        v_ref[:, 2] = -w_ref
        acc = k.velocity_gain * (v_ref - v)
        v2 = k.touchdown_speed**2
        to_go = np.where(h > 0.0, np.clip((w * np.abs(w) - v2) / np.maximum(w_ref * w_ref - v2, 1e-9), 0.0, 1.0), 0.0)  # (w|w| - v_td^2) / 2h a_b
        acc[:, 2] += self.gravity + self.braking * to_go
        force = m[:, None] * (acc - self.acceleration.estimate)
        vert = np.maximum(force[:, 2], 1e-6)
        horiz = np.hypot(force[:, 0], force[:, 1])
        most = vert * np.tan(np.deg2rad(k.max_tilt_deg))
        force[:, :2] *= np.where(horiz > most, most / np.maximum(horiz, 1e-12), 1.0)[:, None]
        force[:, 2] = vert
        return force

    def __call__(self, obs: np.ndarray, truth: Truth) -> np.ndarray:
        self.sent[truth.episode_start] = 0.0  # the env's queue starts empty (zero actions) with each episode
        acted = self.sent[:, 0]
        rcs = self.lander.rcs
        yaw = acted[:, 6] * rcs.yaw_torque_nm if rcs.enabled else 0.0
        thrust = thrust_from_action(acted[:, :6], self.lander)
        disturbance = self.observer.update(truth, thrust, yaw)
        self.acceleration.update(truth, thrust)
        torque, axial = self.attitude.command(self.guidance(truth), truth)
        torque -= disturbance if rcs.enabled else np.pad(disturbance[:, :2], ((0, 0), (0, 1)))  # yaw only where an RCS can answer it
        action = self.attitude.allocate(torque, axial, truth)
        self.sent = np.concatenate([self.sent[:, 1:], action[:, None]], axis=1)
        return action
