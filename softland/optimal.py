"""Fuel-optimal powered descent by lossless convexification: the bound every landing is measured
against, and the plan the ``lcvx`` controller flies (needs the ``optimal`` extra: cvxpy, clarabel).

The 3-DOF problem (Açıkmeşe & Ploen, JGCD 30(5), 2007; Blackmore, Açıkmeşe & Scharf, JGCD
33(4), 2010): a point of mass m with net thrust T, ṙ = v, v̇ = T/m + g, ṁ = −α‖T‖, and
ρ1 ≤ ‖T‖ ≤ ρ2, the thrust within ``max_tilt_deg`` of vertical, h ≥ 0, arrival at the target
(the origin) with ‖v − v_target‖ ≤ v_tol, and m ≥ m_dry at the end. For the lander, six
thrusters canted by φ give ρ1 = 6 T_min cos φ, ρ2 = 6 T_max cos φ and α = 1/(I_sp g0 cos φ):
the cant costs 1/cos φ of propellant per newton of net thrust. Every 6-DOF trajectory of the
simulator with the same end conditions is feasible for this relaxation (its attitude dynamics,
wind and unequal throttles only add constraints or cost), so its optimum bounds the
propellant of any landing from below, up to the discretisation error.

Convexification: with z = ln m, u = T/m, σ = Γ/m, ‖u‖ ≤ σ relaxes ‖T‖ = Γ losslessly, and
ρ1 e^{−z} ≤ σ ≤ ρ2 e^{−z} is replaced by its second- and first-order expansions about
z_ref(t) = ln(m0 − α ρ2 t). Controls are first-order hold between N + 1 nodes, for which the
double integrator's discretisation is exact. The final time is found by a one-dimensional
search; the problem is built once (cvxpy's DPP) and re-solved with new parameters.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from softland.scenario import ScenarioConfig


@dataclass(frozen=True)
class PointMassLander:
    """The 3-DOF view of a scenario's lander."""

    rho1: float  # N, least net thrust
    rho2: float  # N, most net thrust
    alpha: float  # kg/s per N of net thrust
    gravity: float  # m/s^2, along -z
    dry_mass: float  # kg

    @classmethod
    def from_scenario(cls, scenario: ScenarioConfig) -> PointMassLander:
        lander = scenario.lander
        cos_cant = math.cos(math.radians(lander.cant_deg))
        return cls(6 * lander.t_min * cos_cant, 6 * lander.t_max * cos_cant, 1.0 / (lander.isp * lander.g0 * cos_cant),
                   scenario.world.gravity, lander.dry_mass)


@dataclass(frozen=True)
class Plan:
    """A solved descent: node times and states, thrust accelerations u = T/m, and its propellant."""

    t: np.ndarray  # (N+1,) s
    position: np.ndarray  # (N+1, 3)
    velocity: np.ndarray  # (N+1, 3)
    mass: np.ndarray  # (N+1,)
    acceleration: np.ndarray  # (N+1, 3) thrust acceleration u, first-order hold between nodes
    fuel: float  # kg

    @property
    def final_time(self) -> float:
        return float(self.t[-1])

    def thrust_at(self, t: float) -> np.ndarray:
        """The net thrust vector (N) at time t (clamped to the plan): m u, interpolated."""
        t = min(max(t, 0.0), self.final_time)
        u = np.array([np.interp(t, self.t, self.acceleration[:, i]) for i in range(3)])
        return float(np.interp(t, self.t, self.mass)) * u


class FuelOptimalDescent:
    """Minimum-propellant descent to the origin at a given final time, re-solvable for any start.

    ``nodes``: N intervals. ``max_tilt_deg``: thrust pointing limit. ``v_target``, ``v_tol``:
    the arrival velocity set ‖v(t_f) − v_target‖ ≤ v_tol. ``glide_slope_deg``: optional cone
    ‖r_xy‖ tan(γ) ≤ h about the target. ``upright_s``, ``upright_tilt_deg``: a tighter pointing
    limit over the last seconds, so that a controller with a finite attitude rate arrives upright.
    """

    def __init__(self, lander: PointMassLander, nodes: int = 40, max_tilt_deg: float = 30.0,
                 v_target=(0.0, 0.0, 0.0), v_tol: float = 0.0, glide_slope_deg: float | None = None,
                 upright_s: float = 0.0, upright_tilt_deg: float = 0.0):
        try:
            import cvxpy as cp
        except ImportError:
            raise ImportError("the convex guidance needs the optimal extra: pip install 'softland-rl[optimal]' (cvxpy, clarabel)") from None

        self.lander, self.nodes, self.v_target = lander, nodes, tuple(float(x) for x in v_target)
        self.cos_tilt = (math.cos(math.radians(max_tilt_deg)), math.cos(math.radians(upright_tilt_deg)))
        self.upright_s = upright_s
        n, L = nodes, lander
        g = np.array([0.0, 0.0, -L.gravity])
        self.r, self.v = cp.Variable((n + 1, 3)), cp.Variable((n + 1, 3))
        self.u, self.sigma = cp.Variable((n + 1, 3)), cp.Variable(n + 1)
        self.w = cp.Variable(n + 1)  # z - z_ref: the log-mass above its lowest possible value
        self.r0, self.v0 = cp.Parameter(3), cp.Parameter(3)
        self.dt, self.dt2 = cp.Parameter(nonneg=True), cp.Parameter(nonneg=True)
        self.dz_ref = cp.Parameter(n)  # z_ref[k+1] - z_ref[k]
        self.mu1, self.mu2 = cp.Parameter(n + 1, nonneg=True), cp.Parameter(n + 1, nonneg=True)  # rho e^{-z_ref}
        self.w_max = cp.Parameter(n + 1, nonneg=True)  # ln(m0 - alpha rho1 t) - z_ref: the highest mass
        self.w_dry = cp.Parameter()  # ln(m_dry) - z_ref[N]
        self.cos_limit = cp.Parameter(n + 1, nonneg=True)  # cos of the pointing limit at each node
        r, v, u, s, w = self.r, self.v, self.u, self.sigma, self.w
        cons = [
            r[0] == self.r0, v[0] == self.v0, w[0] == 0,
            r[1:] == r[:-1] + self.dt * v[:-1] + self.dt2 * (u[:-1] / 3 + u[1:] / 6) + np.tile(g / 2, (n, 1)) * self.dt2,
            v[1:] == v[:-1] + self.dt * (u[:-1] + u[1:]) / 2 + np.tile(g, (n, 1)) * self.dt,
            w[1:] == w[:-1] - self.dz_ref - L.alpha * self.dt * (s[:-1] + s[1:]) / 2,
            cp.norm(u, axis=1) <= s,
            cp.multiply(self.mu1, 1 - w + cp.square(w) / 2) <= s,  # rho1 e^{-z}, second order
            s <= cp.multiply(self.mu2, 1 - w),  # rho2 e^{-z}, first order
            w >= 0, w <= self.w_max, w[n] >= self.w_dry,
            u[:, 2] >= cp.multiply(self.cos_limit, s),
            r[:, 2] >= 0, r[n] == 0,
            cp.norm(v[n] - np.asarray(v_target, dtype=float)) <= v_tol,
        ]
        if glide_slope_deg is not None:
            cons.append(cp.norm(r[:, :2], axis=1) * math.tan(math.radians(glide_slope_deg)) <= r[:, 2])
        self.problem = cp.Problem(cp.Maximize(w[n]), cons)

    def solve(self, position, velocity, mass: float, final_time: float) -> Plan | None:
        """The optimum at ``final_time`` from this state, or None where it is infeasible."""
        import cvxpy as cp

        n, L = self.nodes, self.lander
        t = np.linspace(0.0, final_time, n + 1)
        low = mass - L.alpha * L.rho2 * t  # the lightest the lander can be at t
        if low[-1] <= 0:
            return None
        z_ref = np.log(low)
        self.r0.value, self.v0.value = np.asarray(position, float), np.asarray(velocity, float)
        self.dt.value = final_time / n
        self.dt2.value = self.dt.value ** 2
        self.dz_ref.value = np.diff(z_ref)
        self.mu1.value, self.mu2.value = L.rho1 * np.exp(-z_ref), L.rho2 * np.exp(-z_ref)
        self.w_max.value = np.log(mass - L.alpha * L.rho1 * t) - z_ref
        self.w_dry.value = math.log(L.dry_mass) - z_ref[-1]
        self.cos_limit.value = np.where(t >= final_time - self.upright_s, *self.cos_tilt[::-1])
        try:
            with warnings.catch_warnings():  # "optimal_inaccurate" is judged below, not printed
                warnings.simplefilter("ignore", UserWarning)
                # no warm start: cvxpy would update one Clarabel solver in place, whose result then
                # depends on the problems solved before it in this process (by up to ~0.1 m of a plan)
                self.problem.solve(solver=cp.CLARABEL, warm_start=False)
        except cp.SolverError:
            return None
        if self.problem.status not in ("optimal", "optimal_inaccurate") or self.w.value is None:
            return None
        m = np.exp(self.w.value + z_ref)
        return Plan(t, self.r.value.copy(), self.v.value.copy(), m, self.u.value.copy(), float(mass - m[-1]))

    def solve_free_time(self, position, velocity, mass: float, t_range: tuple[float, float] = (2.0, 60.0),
                        grid: int = 12, tol: float = 0.05) -> Plan | None:
        """The optimum over the final time: a grid over ``t_range``, then a golden-section search
        about the best grid point (the propellant is unimodal in t_f on its feasible interval)."""
        # the grid starts at the free-fall time to the ground, which no landing can beat
        h, vz = float(position[2]), float(velocity[2])
        g = self.lander.gravity
        t_fall = (vz + math.sqrt(vz * vz + 2 * g * max(h, 0.0))) / g if g > 0 else t_range[0]
        times = np.linspace(max(t_range[0], t_fall), max(t_range[1], t_fall + 1.0), grid)
        plans = [self.solve(position, velocity, mass, tf) for tf in times]
        fuel = [p.fuel if p is not None else math.inf for p in plans]
        best = int(np.argmin(fuel))
        if not math.isfinite(fuel[best]):
            return None
        lo, hi = times[max(best - 1, 0)], times[min(best + 1, grid - 1)]
        memo = {times[best]: plans[best]}

        def plan_at(tf):
            if tf not in memo:
                memo[tf] = self.solve(position, velocity, mass, tf)
            return memo[tf]

        def cost(tf):
            p = plan_at(tf)
            return p.fuel if p is not None else math.inf

        phi = (math.sqrt(5) - 1) / 2
        a, b = lo + (1 - phi) * (hi - lo), lo + phi * (hi - lo)
        while hi - lo > tol:
            if cost(a) <= cost(b):
                hi, b = b, a
                a = lo + (1 - phi) * (hi - lo)
            else:
                lo, a = a, b
                b = lo + phi * (hi - lo)
        feasible = [p for p in memo.values() if p is not None]
        return min(feasible, key=lambda p: p.fuel)


@dataclass(frozen=True)
class PlanSettings:
    """A plan meant to be flown: margins the 3-DOF optimum leaves for the attitude dynamics."""

    nodes: int = 30
    max_tilt_deg: float = 15.0  # thrust pointing limit
    upright_s: float = 2.0  # over the last seconds the thrust stays within upright_tilt_deg: touchdown needs < 10 deg
    upright_tilt_deg: float = 3.0
    touchdown_speed: float = 1.3  # m/s, straight down at the target
    thrust_margin: tuple[float, float] = (0.12, 0.12)  # the plan uses [rho1 (1 + lower), rho2 (1 - upper)]: room for attitude torque


def flight_plan_problem(scenario: ScenarioConfig, settings: PlanSettings = PlanSettings()) -> FuelOptimalDescent:
    """The descent that the ``lcvx`` controller and the precision task's reference fly."""
    full = PointMassLander.from_scenario(scenario)
    lower, upper = settings.thrust_margin
    model = PointMassLander(full.rho1 * (1 + lower), full.rho2 * (1 - upper), full.alpha, full.gravity, full.dry_mass)
    return FuelOptimalDescent(model, settings.nodes, settings.max_tilt_deg, (0.0, 0.0, -settings.touchdown_speed), 0.0,
                              upright_s=settings.upright_s, upright_tilt_deg=settings.upright_tilt_deg)


def fuel_bound_problem(scenario: ScenarioConfig, nodes: int = 40) -> FuelOptimalDescent:
    """The relaxation whose optimum bounds a soft pinpoint landing's propellant from below: the
    thrust within the crash tilt, arrival at the target at any speed under v_lim."""
    return FuelOptimalDescent(PointMassLander.from_scenario(scenario), nodes, scenario.limits.crash_attitude_deg,
                              (0.0, 0.0, 0.0), scenario.limits.touchdown_speed)



def plan_inputs(scenario: ScenarioConfig) -> tuple:
    """What a precision plan depends on besides the initial state: the nominal lander, gravity, the
    plan's thrust margin and the flight's time limit. Envs that differ anywhere else (the campaign,
    the observation, the reward, the initial box) share their landers' plans."""
    return scenario.lander, scenario.world.gravity, tuple(scenario.reference.plan_thrust_margin), scenario.sim.t_final


def implausible_plan(plan: Plan, key) -> str | None:
    """What makes ``plan`` no plan of the lander that ``key`` (a :class:`PlanCache` key) names, or None:
    shapes, finite values, times from 0 increasing, and its start at the key's initial state and mass."""
    _, state, mass = key
    k, vectors = plan.t.shape, (plan.position, plan.velocity, plan.acceleration)
    if not (len(k) == 1 and k[0] >= 2 and plan.mass.shape == k and all(a.shape == (k[0], 3) for a in vectors)):
        return "arrays of the wrong shapes"
    if not all(np.isfinite(a).all() for a in (plan.t, plan.mass, *vectors)):
        return "values that are not finite"
    if not (np.isfinite(plan.fuel) and 0.0 <= plan.fuel <= mass):
        return f"a propellant of {plan.fuel} kg"
    if plan.t[0] != 0.0 or not (np.diff(plan.t) > 0).all():
        return "times that do not start at 0 and increase"
    start = np.frombuffer(state, dtype=float)
    if start.shape != (6,) or not (np.allclose(plan.position[0], start[:3], rtol=0, atol=1e-3)
                                   and np.allclose(plan.velocity[0], start[3:], rtol=0, atol=1e-3) and abs(plan.mass[0] - mass) <= 1e-3):
        return "a start that is not its lander's initial state"
    return None


class PlanCache(dict):
    """A plan memo for :class:`softland.env.vector.VectorLanderEnv` (its ``plan_memo``) that also
    keeps every plan it is given in ``directory`` as a :class:`softland.checkpoint.KeyedRecords`
    record (JSON: the planner's settings, the lander, gravity, margin, time limit, initial state
    and mass beside the plan), so another process (a resumed robustness run) finds it there
    instead of solving again. Keys are the env's (:func:`plan_inputs`, initial position and
    velocity bytes, initial mass). A record of other inputs, or a plan that is not its lander's
    (:func:`implausible_plan`), is solved again."""

    VERSION = 4  # bump when the planner or its solve changes: old records are then never used

    def __init__(self, directory: Path):
        from softland.checkpoint import KeyedRecords

        super().__init__()
        self.records = KeyedRecords(directory, "plan", self.VERSION)
        self._inputs: dict = {}  # plan_inputs -> those inputs as data, made once

    def _record_inputs(self, key) -> dict:
        from softland.scenario import main_engine_inputs

        inputs, state, mass = key
        if inputs not in self._inputs:
            lander, gravity, margin, t_final = inputs
            self._inputs[inputs] = {"planner": repr(PlanSettings()), "lander": main_engine_inputs(lander), "gravity": gravity,
                                    "thrust_margin": list(margin), "t_final": t_final}
        return {**self._inputs[inputs], "initial_state": np.frombuffer(state, dtype=float).tolist(), "initial_mass": float(mass)}

    def get(self, key, default=None):
        if dict.__contains__(self, key):
            return dict.__getitem__(self, key)
        stored = self.records.load(self._record_inputs(key), lambda r: _implausible_plan_record(r, key))
        if stored is None:
            return default
        plan = _plan_of(stored)
        dict.__setitem__(self, key, plan)
        return plan

    def __setitem__(self, key, plan: Plan) -> None:
        dict.__setitem__(self, key, plan)
        self.records.save(self._record_inputs(key), {  # where it cannot be kept, the plan is used all the same
            "t": plan.t.tolist(), "position": plan.position.tolist(), "velocity": plan.velocity.tolist(),
            "mass": plan.mass.tolist(), "acceleration": plan.acceleration.tolist(), "fuel": float(plan.fuel)})


def _plan_of(stored: dict) -> Plan:
    return Plan(*(np.array(stored[k], dtype=float) for k in ("t", "position", "velocity", "mass", "acceleration")),
                float(stored["fuel"]))


def _implausible_plan_record(stored, key) -> str | None:
    try:
        plan = _plan_of(stored)
    except (TypeError, KeyError, ValueError) as e:
        return f"not a plan ({e})"
    return implausible_plan(plan, key)
