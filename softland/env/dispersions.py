"""Dispersions (issue 20): each episode's lander differs from the nominal one as a campaign
(:class:`softland.scenario.DispersionConfig`) says, drawn from the lander's own generator.

Every lander draws the same 29 uniforms per episode whichever keys are on (so switching one key
on leaves every other key's draws alone), then the Gaussian noise of the keys that need it:
``thrust_noise`` (T, 6) and ``nav_noise`` (T + 1, 12) for the episode's T control periods.
The draws depend on the lander's seed only, never on the batch size.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from softland.scenario import DispersionConfig, ScenarioConfig
from softland.sim.dynamics import LanderParams
from softland.sim.thrusters import thruster_directions, thruster_positions

UNIFORMS = 29  # wet mass 1, I_sp 1, gains 6, misalignment 6 + 6, centre of mass 3, inertia 3, engine-out 3


class Dispersed(NamedTuple):
    """One episode's lander per row (N leading)."""

    wet_mass: np.ndarray  # (N,) kg
    params: LanderParams  # per-lander force/torque matrices, inertia, I_sp g0, dry mass
    gain: np.ndarray  # (N, 6) thrust multipliers
    failed: np.ndarray  # (N,) int: the thruster that fails, -1 for none
    fail_time: np.ndarray  # (N,) s
    stuck: np.ndarray  # (N,) N: a stuck thruster's held thrust, NaN until it fails
    thrust_noise: np.ndarray | None  # (N, T, 6) standard normals, float32
    nav_noise: np.ndarray | None  # (N, T + 1, 12) standard normals, float32
    delay: np.ndarray | None = None  # (N,) int: each lander's actuation delay, where the campaign draws it


def draw(rng: np.random.Generator, cfg: DispersionConfig, steps: int) -> tuple:
    """One lander's draws for one episode: (uniforms (29,), thrust noise, nav noise, delay). The delay
    is None unless the campaign draws it, and is drawn last, so that a fixed delay's campaigns draw as before."""
    u = rng.random(UNIFORMS)
    thrust = rng.standard_normal((steps, 6), dtype=np.float32) if cfg.thrust_noise_pct > 0 else None
    n = cfg.nav_noise
    nav = rng.standard_normal((steps + 1, 12), dtype=np.float32) if (n.position_m or n.velocity_mps or n.attitude_deg or n.rate_dps) else None
    delay = int(rng.integers(cfg.delay_range[0], cfg.delay_range[1] + 1)) if cfg.drawn_delay else None
    return u, thrust, nav, delay


def _tilted(d: np.ndarray, angle: np.ndarray, azimuth: np.ndarray) -> np.ndarray:
    """Unit vectors d (6, 3) each tilted by ``angle`` (N, 6) towards ``azimuth`` (N, 6) about itself: (N, 6, 3)."""
    helper = np.where(np.abs(d[:, 2:3]) < 0.9, [0.0, 0.0, 1.0], [1.0, 0.0, 0.0])
    e1 = np.cross(d, helper)
    e1 /= np.linalg.norm(e1, axis=1, keepdims=True)
    e2 = np.cross(d, e1)
    side = np.cos(azimuth)[..., None] * e1 + np.sin(azimuth)[..., None] * e2
    return np.cos(angle)[..., None] * d + np.sin(angle)[..., None] * side


def dispersed(u: np.ndarray, cfg: DispersionConfig, scenario: ScenarioConfig, nominal: LanderParams) -> Dispersed:
    """The landers of uniforms ``u`` (N, 29); noise arrays are attached by the caller."""
    lander, n = scenario.lander, u.shape[0]

    def sym(x, pct):  # uniform within +-pct % of 1
        return 1.0 + pct / 100.0 * (2.0 * x - 1.0)

    wet = lander.wet_mass * sym(u[:, 0], cfg.wet_mass_pct)
    exhaust = nominal.exhaust_velocity * sym(u[:, 1], cfg.isp_pct)
    gain = sym(u[:, 2:8], cfg.thrust_bias_pct)
    d = _tilted(thruster_directions(lander), np.deg2rad(cfg.misalignment_deg) * u[:, 8:14], 2.0 * np.pi * u[:, 14:20])
    com = cfg.com_offset_m * (2.0 * u[:, 20:23] - 1.0)
    arm = thruster_positions(lander)[None] - com[:, None, :]  # (N, 6, 3) from the centre of mass
    inertia = nominal.inertia_per_mass * sym(u[:, 23:26], cfg.inertia_pct)
    out = cfg.engine_out
    fails = u[:, 26] < out.probability
    failed = np.where(fails, np.minimum((u[:, 27] * 6).astype(np.int64), 5), -1)
    fail_time = out.time[0] + (out.time[1] - out.time[0]) * u[:, 28]
    params = LanderParams(np.transpose(d, (0, 2, 1)).copy(), np.transpose(np.cross(arm, d), (0, 2, 1)).copy(), inertia,
                          nominal.gravity, exhaust, wet - lander.fuel_mass)
    return Dispersed(wet, params, gain, failed, fail_time, np.full(n, np.nan), None, None)


def refresh(batch: Dispersed | None, idx: np.ndarray, draws: list[tuple], cfg: DispersionConfig, scenario: ScenarioConfig,
            nominal: LanderParams, num_envs: int) -> Dispersed:
    """``batch`` (made on first use, for ``num_envs`` landers) with landers ``idx`` drawn anew from
    ``draws`` (theirs, of :func:`draw`)."""
    new = dispersed(np.stack([d[0] for d in draws]), cfg, scenario, nominal)
    if batch is None:
        whole = dispersed(np.full((num_envs, UNIFORMS), 0.5), cfg, scenario, nominal)
        noise = [np.zeros((num_envs, *a.shape), dtype=np.float32) if a is not None else None for a in draws[0][1:3]]
        batch = whole._replace(thrust_noise=noise[0], nav_noise=noise[1])
    for full, part in zip((batch.wet_mass, *batch.params[:3], batch.params.exhaust_velocity, batch.params.dry_mass, batch.gain, batch.failed,
                           batch.fail_time, batch.stuck),
                          (new.wet_mass, *new.params[:3], new.params.exhaust_velocity, new.params.dry_mass, new.gain, new.failed,
                           new.fail_time, new.stuck)):
        full[idx] = part
    for k, full in ((1, batch.thrust_noise), (2, batch.nav_noise)):
        if full is not None:
            full[idx] = np.stack([dr[k] for dr in draws])
    if cfg.drawn_delay:
        if batch.delay is None:
            batch = batch._replace(delay=np.full(num_envs, cfg.delay_range[1], dtype=np.int64))
        batch.delay[idx] = [dr[3] for dr in draws]
    return batch


def delayed(commands: np.ndarray, action: np.ndarray, delay: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``delay_steps``: (the command given that many control periods ago, which takes effect now; the
    queue ``commands`` (N, D, 6) with ``action`` joined). ``delay`` (N,) in 0..D: each lander's own
    delay, where the campaign draws it; without, every lander's is D."""
    if delay is None:
        return commands[:, 0].copy(), np.concatenate([commands[:, 1:], action[:, None]], axis=1)
    sent = np.concatenate([commands, action[:, None]], axis=1)  # oldest first: [D - d] was sent d periods ago
    return sent[np.arange(len(delay)), commands.shape[1] - delay], sent[:, 1:]


def thruster_out(d: Dispersed, time: np.ndarray) -> np.ndarray:
    """(N,) bool: the lander's failed thruster is out in the control period starting at ``time`` (N,)."""
    return (d.failed >= 0) & (time >= d.fail_time)
