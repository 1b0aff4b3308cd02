"""The landing scenario as typed config: lander (Table 1), world, reward (Eqs. 30-36),
limits, reference velocity (Eq. 31), initial-state box and wind.

``experiments/scenarios/paper.yaml`` holds the defaults below; every value the
paper leaves unstated is documented in ``docs/paper-notes.md``.
"""

from __future__ import annotations

import importlib.util
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

from softland.config import EXPERIMENTS_DIR, ConfigError, check, check_bounds, find_config, from_dict, read_yaml, to_dict

Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class RcsConfig:
    """Attitude-control thrusters for yaw, which the canted main thrusters cannot give (Eq. 3): a
    couple of two jets at ``arm`` from the z axis, either way, as a seventh action in [-1, 1]
    (torque = action x ``yaw_torque_nm``). Their propellant comes from the same tank at their own
    ``isp``: each newton-metre burns 1 / (arm isp g0) kg/s. Off (``yaw_torque_nm: 0``) on the paper's lander."""

    yaw_torque_nm: float = 0.0  # the couple's most torque, N m; 0: no RCS
    isp: float = 220.0  # s: hydrazine monopropellant thrusters
    arm: float = 1.5  # m

    def __post_init__(self):
        check(self.yaw_torque_nm >= 0, "yaw_torque_nm", f"must be >= 0 (0: no RCS), got {self.yaw_torque_nm}")
        check(self.isp > 0, "isp", f"must be > 0, got {self.isp}")
        check(self.arm > 0, "arm", f"must be > 0, got {self.arm}")
        check_bounds(self, yaw_torque_nm=(0.0, 1e7), isp=(1.0, 1e5), arm=(1e-3, 1e3))

    @property
    def enabled(self) -> bool:
        return self.yaw_torque_nm > 0.0


@dataclass(frozen=True)
class LanderConfig:
    """Vehicle (Table 1). Thrusters sit on a regular hexagon of radius ``arm`` (L); ``rcs``: an
    attitude-control system for yaw, off on the paper's lander."""

    wet_mass: float = 1700.0  # m0
    fuel_mass: float = 300.0  # unstated in the paper
    size: Vec3 = (3.0, 3.0, 1.0)  # a x b x c; c along z_b
    isp: float = 225.0  # s
    g0: float = 9.80665  # m/s^2, standard gravity for Eq. (8)
    t_min: float = 1080.0  # N
    t_max: float = 2880.0  # N
    arm: float = 2.0  # L, m
    cant_deg: float = 27.0  # phi
    azimuths_deg: tuple[float, ...] = (180.0, 240.0, 300.0, 0.0, 60.0, 120.0)
    rcs: RcsConfig = field(default_factory=RcsConfig)

    def __post_init__(self):
        for key in ("wet_mass", "isp", "g0", "arm", "t_max"):
            check(getattr(self, key) > 0, key, f"must be > 0, got {getattr(self, key)}")
        check(self.fuel_mass >= 0, "fuel_mass", f"must be >= 0, got {self.fuel_mass}")
        check(self.fuel_mass < self.wet_mass, "fuel_mass", "must be < wet_mass (the dry mass must be positive)")
        check(all(s > 0 for s in self.size), "size", f"all sides must be > 0, got {self.size}")
        check(self.t_min >= 0, "t_min", f"must be >= 0, got {self.t_min}")
        check(self.t_min <= self.t_max, "t_min", f"must be <= t_max ({self.t_max}), got {self.t_min}")
        check(0 <= self.cant_deg < 90, "cant_deg", f"must be in [0, 90), got {self.cant_deg}")
        check(len(self.azimuths_deg) == 6, "azimuths_deg", "six thrusters: need 6 azimuths")
        check(self.fuel_mass > 0, "fuel_mass", f"must be > 0 (a lander with no fuel cannot fly), got {self.fuel_mass}")
        check_bounds(self, wet_mass=(1.0, 1e7), size=(0.1, 1e3), isp=(1.0, 1e5), g0=(0.1, 100.0), t_max=(1e-3, 1e9),
                     arm=(1e-3, 1e3), azimuths_deg=(-720.0, 720.0))

    @property
    def dry_mass(self) -> float:
        return self.wet_mass - self.fuel_mass


def scenario_differences(stored, wanted) -> list[str]:
    """How a record's inputs that hold a scenario under ``"scenario"`` differ from ``wanted`` (a
    :class:`~softland.checkpoint.KeyedRecords` comparison): the stored scenario with every key added
    since filled in with its default, so that a new key at its default leaves records made before it
    answering, and one set to anything else does not. A stored scenario that no longer loads is compared as stored."""
    from softland.checkpoint import as_data

    if isinstance(stored, dict) and isinstance(stored.get("scenario"), dict):
        try:
            stored = {**stored, "scenario": as_data(to_dict(from_dict(ScenarioConfig, stored["scenario"], "env")))}
        except (ConfigError, TypeError, ValueError):
            pass
    if not isinstance(stored, dict) or not isinstance(wanted, dict):
        return [] if stored == wanted else ["other inputs"]
    return [f"{k} differs" for k in sorted(set(stored) | set(wanted)) if stored.get(k) != wanted.get(k)]


def main_engine_inputs(lander: LanderConfig) -> dict:
    """The lander as data for a record that the RCS cannot change (a 3-DOF plan or bound of the main
    thrusters): without ``rcs``, so that records made before the RCS existed still answer."""
    out = to_dict(lander)
    out.pop("rcs")
    return out


@dataclass(frozen=True)
class WorldConfig:
    gravity: float = 3.7114  # Mars, m/s^2, acting along -z of the surface frame

    def __post_init__(self):
        check(self.gravity >= 0, "gravity", f"must be >= 0, got {self.gravity}")
        check_bounds(self, gravity=(0.0, 1e3))


@dataclass(frozen=True)
class SimConfig:
    dt: float = 0.2  # Ts: control period, thrust held constant over it
    substeps: int = 1  # RK4 steps per control period
    t_final: float = 50.0  # Tf: episode time limit
    # reaching Tf: "truncate" (time limit, values bootstrap) or "fail" (a failed landing, terminated and charged eta)
    timeout: Literal["truncate", "fail"] = "truncate"
    # how the step (softland.env.kernel) runs: "numba" (compiled, the fast extra), "python" (interpreted;
    # equal to rounding, docs/reproducibility.md) or "auto" (numba where installed); every record names the one that ran
    kernel: Literal["auto", "numba", "python"] = "auto"

    def __post_init__(self):
        check(self.dt > 0, "dt", f"must be > 0, got {self.dt}")
        check(self.substeps >= 1, "substeps", f"must be >= 1, got {self.substeps}")
        check(self.t_final >= self.dt, "t_final", f"must be >= dt ({self.dt}), got {self.t_final}")
        check_bounds(self, dt=(1e-4, 10.0), substeps=(1, 1000), t_final=(1e-4, 1e6))


@dataclass(frozen=True)
class WindConfig:
    """Horizontal disturbance force (Section 2.1): a constant per-episode part plus
    sinusoidal gusts, all drawn at reset from the lander's own generator."""

    enabled: bool = True
    steady_force: float = 20.0  # N, each horizontal component of the steady part is uniform in +-this
    gust_amplitude: float = 10.0  # N, each gust component's amplitude is uniform in [0, this]
    gust_period: tuple[float, float] = (4.0, 20.0)  # s, range of gust periods
    gust_components: int = 3

    def __post_init__(self):
        check(self.steady_force >= 0, "steady_force", "must be >= 0")
        check(self.gust_amplitude >= 0, "gust_amplitude", "must be >= 0")
        check(0 < self.gust_period[0] <= self.gust_period[1], "gust_period", "need 0 < low <= high")
        check(self.gust_components >= 0, "gust_components", "must be >= 0")
        check_bounds(self, steady_force=(0.0, 1e8), gust_amplitude=(0.0, 1e8), gust_period=(1e-3, 1e6), gust_components=(0, 100))


@dataclass(frozen=True)
class ReferenceConfig:
    """Reference velocity. ``guidance``: Eq. (31); ``constant``: v_ref = ``velocity`` (Fig. 6);
    ``optimal``: each lander tracks its own fuel-optimal plan, solved at reset from its initial
    state (the precision task; needs the ``optimal`` extra). The initial velocities are drawn
    about Eq. (31)'s field in every mode."""

    mode: Literal["guidance", "constant", "optimal"] = "guidance"
    k_v1: float = 20.0
    k_v2: float = 20.0
    h1: float = 50.0
    r1: Vec3 = (0.0, 0.0, -50.0)
    r2: Vec3 = (0.0, 0.0, -30.0)
    velocity: Vec3 = (0.0, 0.0, 0.0)
    plan_thrust_margin: tuple[float, float] = (0.12, 0.12)  # optimal: the plan's net thrust stays in [rho1 (1 + lower), rho2 (1 - upper)]
    plan_position_gain: float = 0.0  # optimal, 1/s: v_ref = v_plan - gain (r - r_plan) horizontally, a field about the plan

    def __post_init__(self):
        check(len(self.plan_thrust_margin) == 2 and all(0 <= m < 0.5 for m in self.plan_thrust_margin), "plan_thrust_margin",
              f"must be [lower, upper], each in [0, 0.5), got {list(self.plan_thrust_margin)}")
        check(self.plan_position_gain >= 0, "plan_position_gain", f"must be >= 0, got {self.plan_position_gain}")
        check(self.k_v1 > 0, "k_v1", f"must be > 0, got {self.k_v1}")
        check(self.k_v2 > 0, "k_v2", f"must be > 0, got {self.k_v2}")
        check(self.h1 >= 0, "h1", f"must be >= 0, got {self.h1}")
        check_bounds(self, k_v1=(1e-3, 1e6), k_v2=(1e-3, 1e6), h1=(0.0, 1e6), r1=(-1e6, 1e6), r2=(-1e6, 1e6), velocity=(-1e4, 1e4),
                     plan_position_gain=(0.0, 1e3))


@dataclass(frozen=True)
class RewardConfig:
    """Signed coefficients of Eq. (36): r = r_fuel + r_vel + r_crash + r_constant + r_goal."""

    goal: float = 200.0  # lambda, Eq. (30)
    velocity: float = -0.2  # beta, per m/s of |v - v_ref|, Eq. (32)
    crash: float = -100.0  # eta, Eq. (33); also charged for a hard landing or running out of fuel
    fuel: float = -0.1  # alpha, per kg/s of mass flow, Eq. (34)
    constant: float = 1.5  # kappa, Eq. (35)
    position: float = 0.0  # per m of |r - r_ref| (optimal reference only): the precision task's tracking
    landing_error: float = 0.0  # per m of horizontal distance from the target, charged at touchdown

    def __post_init__(self):
        check(self.goal >= 0, "goal", "lambda is a bonus: must be >= 0")
        check(self.velocity <= 0, "velocity", "beta is a penalty: must be <= 0")
        check(self.crash <= 0, "crash", "eta is a penalty: must be <= 0")
        check(self.fuel <= 0, "fuel", "alpha is a penalty: must be <= 0")
        check(self.position <= 0, "position", "a penalty: must be <= 0")
        check(self.landing_error <= 0, "landing_error", "a penalty: must be <= 0")
        check_bounds(self, goal=(0.0, 1e6), velocity=(-1e6, 0.0), crash=(-1e6, 0.0), fuel=(-1e6, 0.0), constant=(-1e6, 1e6),
                     position=(-1e6, 0.0), landing_error=(-1e6, 0.0))


@dataclass(frozen=True)
class ObservationConfig:
    """Eq. (38) plus optional extras. Section 3.2 says the observation must "include position,
    velocity, attitude, and angular rate", but Eq. (38) as printed has no position; the paper
    configs keep Eq. (38), ``position: true`` adds it (docs/paper-notes.md)."""

    position: bool = False  # append r / position_scale (x, y, h)
    position_scale: float = 100.0  # m
    mass: bool = False  # append the fuel fraction left, (m - m_dry) / m_fuel
    stopping_speed: bool = False  # append sqrt(2 g h) / 10 m/s of the height h: the descent speed a deceleration of g stops within h
    plan: bool = False  # optimal reference: append (r - r_ref) / plan_error_scale and C_e^b u_ref / g
    plan_error_scale: float = 100.0  # m
    previous_action: bool = False  # append the action the policy gave in the last period (zeros after a reset)
    failure: bool = False  # dispersions' engine_out: append a one-hot of the thruster that is out (zeros until it fails)
    disturbance: bool = False  # append the angular acceleration the lander met beyond its last action's, low-passed (softland.env.disturbance)
    history: int = 1  # frames: the observation above now, then the history - 1 before it (a new episode repeats its first)

    def __post_init__(self):
        check(1 <= self.history <= 64, "history", f"must be a whole number of frames in [1, 64], got {self.history!r}")
        check(self.position_scale > 0, "position_scale", f"must be > 0, got {self.position_scale}")
        check(self.plan_error_scale > 0, "plan_error_scale", f"must be > 0, got {self.plan_error_scale}")
        check_bounds(self, position_scale=(1e-3, 1e9), plan_error_scale=(1e-3, 1e9))


@dataclass(frozen=True)
class LimitsConfig:
    """Soft-landing limits (Eq. 30) and the attitude-crash limit (Eq. 33)."""

    touchdown_speed: float = 2.0  # v_lim, m/s
    touchdown_attitude_deg: float = 10.0  # |phi|, |theta| at touchdown
    touchdown_yaw_deg: float | None = None  # |psi| at touchdown; None: no yaw limit (no yaw torque, Eq. 3)
    touchdown_rate: float = 0.2  # omega_lim, rad/s
    crash_attitude_deg: float = 30.0  # |phi| or |theta| beyond this ends the episode

    def __post_init__(self):
        check(self.touchdown_speed > 0, "touchdown_speed", "must be > 0")
        check(0 < self.touchdown_attitude_deg <= 90, "touchdown_attitude_deg", "must be in (0, 90]")
        check(self.touchdown_yaw_deg is None or self.touchdown_yaw_deg > 0, "touchdown_yaw_deg", "must be > 0")
        check(self.touchdown_rate > 0, "touchdown_rate", "must be > 0")
        check(0 < self.crash_attitude_deg <= 90, "crash_attitude_deg", "must be in (0, 90]")
        check_bounds(self, touchdown_speed=(0.0, 1e4), touchdown_rate=(0.0, 1e3))


def _check_box(low: tuple, high: tuple, key: str) -> None:
    for i, (lo, hi) in enumerate(zip(low, high)):
        check(lo <= hi, key, f"range is inverted in component {i}: low {lo} > high {hi}")


@dataclass(frozen=True)
class InitialConfig:
    """Initial-state box, sampled uniformly per lander at reset.

    Velocity is v_ref(r0) + C_b^e dv_b0 (Table 1's dv_b0 ranges).
    """

    position_low: Vec3 = (-100.0, -100.0, 250.0)
    position_high: Vec3 = (100.0, 100.0, 350.0)
    dv_body_low: Vec3 = (-3.0, -3.0, -12.0)
    dv_body_high: Vec3 = (3.0, 3.0, 5.0)
    roll_pitch_deg: float = 5.0  # |phi|, |theta| <= this
    yaw_deg: float = 180.0  # |psi| <= this
    rate: float = 0.01  # |p|, |q| <= this, rad/s; r = 0

    def __post_init__(self):
        _check_box(self.position_low, self.position_high, "position_low")
        _check_box(self.dv_body_low, self.dv_body_high, "dv_body_low")
        check(self.position_low[2] > 0, "position_low", "initial altitude must be > 0")
        check(0 <= self.roll_pitch_deg < 90, "roll_pitch_deg", "must be in [0, 90)")
        check(0 <= self.yaw_deg <= 180, "yaw_deg", "must be in [0, 180]")
        check(self.rate >= 0, "rate", "must be >= 0")
        check_bounds(self, position_low=(-1e6, 1e6), position_high=(-1e6, 1e6), dv_body_low=(-1e4, 1e4), dv_body_high=(-1e4, 1e4),
                     rate=(0.0, 10.0))


@dataclass(frozen=True)
class EngineOutConfig:
    """With ``probability``, one thruster (uniform among the six) fails at a time uniform in ``time``:
    ``off`` gives 0 N from then on, ``stuck`` holds the command it had when it failed."""

    probability: float = 0.0
    time: tuple[float, float] = (0.0, 30.0)  # s
    mode: Literal["off", "stuck"] = "off"

    def __post_init__(self):
        check(0.0 <= self.probability <= 1.0, "probability", f"must be in [0, 1], got {self.probability}")
        check(0.0 <= self.time[0] <= self.time[1], "time", f"must be [earliest, latest] with 0 <= earliest <= latest, got {list(self.time)}")
        check_bounds(self, time=(0.0, 1e6))


@dataclass(frozen=True)
class NavNoiseConfig:
    """Gaussian sigmas of what the policy observes, drawn each control period; the dynamics, the
    ending and the reward use the true state."""

    position_m: float = 0.0
    velocity_mps: float = 0.0
    attitude_deg: float = 0.0  # each component of a small rotation of the observed attitude
    rate_dps: float = 0.0

    def __post_init__(self):
        for k in ("position_m", "velocity_mps", "attitude_deg", "rate_dps"):
            check(getattr(self, k) >= 0, k, f"a standard deviation: must be >= 0, got {getattr(self, k)}")
        check_bounds(self, position_m=(0.0, 1e4), velocity_mps=(0.0, 1e3), attitude_deg=(0.0, 30.0), rate_dps=(0.0, 1e3))


@dataclass(frozen=True)
class DispersionConfig:
    """A Monte Carlo campaign (issue 20): what differs from the nominal lander, drawn per episode
    from each lander's own generator. Every key defaults to no dispersion. docs/paper-notes.md,
    "Dispersions", says how each one enters the dynamics."""

    wet_mass_pct: float = 0.0  # m0 uniform within +-this %; the fuel load stays, so the dry mass moves with it
    isp_pct: float = 0.0  # I_sp uniform within +-this %
    thrust_bias_pct: float = 0.0  # each thruster's gain for the episode, uniform within +-this %
    thrust_noise_pct: float = 0.0  # each thruster, each control period: Gaussian sigma in % of its thrust
    misalignment_deg: float = 0.0  # each thruster's direction tilted by an angle uniform in [0, this], azimuth uniform
    com_offset_m: float = 0.0  # centre of mass offset uniform within +-this per body axis (moves every torque arm)
    inertia_pct: float = 0.0  # each principal inertia uniform within +-this %
    engine_out: EngineOutConfig = field(default_factory=EngineOutConfig)
    nav_noise: NavNoiseConfig = field(default_factory=NavNoiseConfig)
    # commands take effect this many control periods late (the queue starts at a = 0); [lo, hi]: each
    # lander's delay for its episode drawn uniformly from lo..hi (domain randomisation, issue 34)
    delay_steps: int | tuple[int, int] = 0
    wind_scale: float = 1.0  # multiplies every wind amplitude

    def __post_init__(self):
        for k in ("wet_mass_pct", "isp_pct", "thrust_bias_pct", "inertia_pct"):
            check(0.0 <= getattr(self, k) < 50.0, k, f"must be in [0, 50) %, got {getattr(self, k)}")
        check(0.0 <= self.thrust_noise_pct <= 50.0, "thrust_noise_pct", f"must be in [0, 50] %, got {self.thrust_noise_pct}")
        check(0.0 <= self.misalignment_deg <= 10.0, "misalignment_deg", f"must be in [0, 10] degrees, got {self.misalignment_deg}")
        check(0.0 <= self.com_offset_m <= 1.0, "com_offset_m", f"must be in [0, 1] m, got {self.com_offset_m}")
        lo, hi = self.delay_range
        if lo == hi and not isinstance(self.delay_steps, int):  # [k, k] is the fixed delay k, and compares equal to it
            object.__setattr__(self, "delay_steps", lo)
        check(0 <= lo and hi <= 50, "delay_steps", f"must be in [0, 50] control periods, got {self.delay_steps}")
        check(lo <= hi, "delay_steps", f"a range is [lowest, highest], got [{lo}, {hi}]")
        check(0.0 <= self.wind_scale <= 100.0, "wind_scale", f"must be in [0, 100], got {self.wind_scale}")

    @property
    def active(self) -> bool:
        """False for the nominal lander (every key at its default)."""
        return self != DispersionConfig()

    @property
    def delay_range(self) -> tuple[int, int]:
        """(lowest, highest) delay in control periods; equal for a fixed delay."""
        d = self.delay_steps
        return (d, d) if isinstance(d, int) else d

    @property
    def drawn_delay(self) -> bool:
        """Each lander draws its delay (``delay_steps`` a range, not one value)."""
        lo, hi = self.delay_range
        return lo < hi


@dataclass(frozen=True)
class ScenarioConfig:
    lander: LanderConfig = field(default_factory=LanderConfig)
    world: WorldConfig = field(default_factory=WorldConfig)
    sim: SimConfig = field(default_factory=SimConfig)
    wind: WindConfig = field(default_factory=WindConfig)
    reference: ReferenceConfig = field(default_factory=ReferenceConfig)
    reward: RewardConfig = field(default_factory=RewardConfig)
    observation: ObservationConfig = field(default_factory=ObservationConfig)
    limits: LimitsConfig = field(default_factory=LimitsConfig)
    initial: InitialConfig = field(default_factory=InitialConfig)
    dispersions: DispersionConfig = field(default_factory=DispersionConfig)

    def __post_init__(self):
        lander, g, dt = self.lander, self.world.gravity, self.sim.dt
        out = self.dispersions.engine_out
        check(out.probability == 0 or out.time[1] <= self.sim.t_final, "dispersions.engine_out.time",
              f"reaches {out.time[1]} s, past the episode's end (sim.t_final {self.sim.t_final} s): such a draw is no failure at all")
        dry = lander.wet_mass * (1 - self.dispersions.wet_mass_pct / 100) - lander.fuel_mass
        check(dry > 0, "dispersions.wet_mass_pct", f"the lightest dispersed lander ({dry + lander.fuel_mass:.6g} kg) would not hold "
              f"its {lander.fuel_mass:g} kg of fuel")
        check(not self.observation.plan or self.reference.mode == "optimal", "observation.plan", "needs reference.mode: optimal")
        check(self.reference.mode != "optimal" or all(importlib.util.find_spec(m) for m in ("cvxpy", "clarabel")), "reference.mode",
              "optimal needs the optimal extra: pip install 'softland-rl[optimal]' (cvxpy, clarabel)")
        check(self.reward.position == 0 or self.reference.mode == "optimal", "reward.position", "needs reference.mode: optimal")
        check(self.reference.plan_position_gain == 0 or self.reference.mode == "optimal", "reference.plan_position_gain",
              "needs reference.mode: optimal")
        lift = 6 * lander.t_max * math.cos(math.radians(lander.cant_deg))
        weight = lander.wet_mass * g
        check(lift > weight, "lander.t_max",
              f"the lander cannot hover: six thrusters at full thrust lift {lift:.6g} N, the weight m0 g is {weight:.6g} N")
        burn = 6 * lander.t_max / (lander.isp * lander.g0) * dt
        check(burn < lander.fuel_mass, "lander.fuel_mass",
              f"{lander.fuel_mass:g} kg of fuel runs out in the first control period at full thrust (which burns {burn:.6g} kg)")


SCENARIO_DIR = EXPERIMENTS_DIR / "scenarios"


def inline_dispersions(data: dict, base_dir: Path, key: str = "dispersions") -> dict:
    """A scenario mapping whose ``dispersions`` names a campaign file (relative to ``base_dir``, else to
    ``experiments/``) with that file's contents in its place."""
    name = data.get("dispersions") if isinstance(data, dict) else None
    if not isinstance(name, str):
        return data
    try:
        return {**data, "dispersions": read_yaml(find_config(name, "campaign", base_dir))}
    except ConfigError as e:
        raise ConfigError(key, e.message) from None


def load_dispersions(path: str | Path) -> DispersionConfig:
    """Load a dispersion campaign YAML (e.g. ``experiments/dispersions/nominal.yaml``, or by name: ``nominal``)."""
    return from_dict(DispersionConfig, read_yaml(find_config(path, "campaign")))


def load_scenario(path: str | Path | None = None) -> ScenarioConfig:
    """Load a scenario YAML (default: the paper's, ``experiments/scenarios/paper.yaml``)."""
    if path is None:
        path = SCENARIO_DIR / "paper.yaml"
        if not path.exists():  # installed without the experiments folder
            return ScenarioConfig()
    path = find_config(path, "scenario")  # a file, or a shipped scenario by name (precision)
    return from_dict(ScenarioConfig, inline_dispersions(read_yaml(path), path.parent))
