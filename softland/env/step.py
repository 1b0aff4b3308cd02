"""One control period of a batch of landers, in NumPy arrays: Eq. (39) and the fuel limit, the
wind, RK4 on Eqs. (4)-(9), the reference, Eq. (38), Eqs. (30) and (33) and the reward terms.
It is the reference that :class:`softland.env.kernel.CompiledStep` compiles, and
``tests/test_kernel.py`` holds the two to each other.
"""

from __future__ import annotations

import numpy as np

from softland.env import dispersions as disp
from softland.env.observation import observe
from softland.env.outcome import Outcome, classify
from softland.env.reference import plan_reference
from softland.env.reward import REWARD_TERMS, reward_terms
from softland.env.wind import wind_force
from softland.scenario import ScenarioConfig
from softland.sim.dynamics import MASS, POS, QUAT, flow, fuel_limited_thrust, rk4_step
from softland.sim.rotation import dcm_earth_to_body
from softland.sim.thrusters import rcs_couple, thrust_from_action


def control_periods(time: np.ndarray, dt: float) -> np.ndarray:
    """Each lander's control periods flown in its episode so far, from its clock."""
    return np.rint(time / dt).astype(np.int64)


class NumpyStep:
    """The step of ``scenario``'s landers of nominal parameters ``params``, called as
    :class:`~softland.env.kernel.CompiledStep` is."""

    def __init__(self, scenario: ScenarioConfig, params, descent: float):
        self.scenario, self.params, self.descent = scenario, params, descent  # descent: past a plan's end, straight down at this rate
        self.writes_stuck = scenario.dispersions.engine_out.mode == "stuck"  # a failed thruster's held thrust

    def __call__(self, state, time, action, wind, plan, dispersed):
        """(state, time, obs, reward, Ending, reward terms by name, mass flow, thrust) after one control
        period of the (valid, clipped) ``action``; ``plan``: each lander's optimal reference
        (:class:`~softland.env.reference.PlanReference`), or None; ``dispersed``: each lander's dispersions, or None."""
        cfg = self.scenario
        dt = cfg.sim.dt
        params, thrust = self.params, thrust_from_action(action[:, :6], cfg.lander)
        if dispersed is not None:
            params = dispersed.params
            thrust = disp.actual_thrust(thrust, dispersed, control_periods(time, dt), time, cfg.dispersions)
        couple = None
        if cfg.lander.rcs.enabled:  # the seventh action: the RCS's yaw couple, from the same tank
            torque, rcs_flow = rcs_couple(action[:, 6], cfg.lander)
            thrust, exhausted, scale = fuel_limited_thrust(thrust, state[:, MASS], params, dt, rcs_flow)
            couple = (torque * scale, rcs_flow * scale)
        else:
            thrust, exhausted = fuel_limited_thrust(thrust, state[:, MASS], params, dt)
        ext = wind_force(wind, time) if cfg.wind.enabled else np.zeros((state.shape[0], 3))
        s = rk4_step(state, thrust, ext, params, dt, cfg.sim.substeps, couple)
        time = time + dt
        ref = None if plan is None else plan_reference(plan, time, self.descent, self.params.gravity)
        dry = None if dispersed is None else params.dry_mass
        obs, cos_euler, v_err = observe(s, dcm_earth_to_body(s[:, QUAT]), cfg, ref, dry)
        if dispersed is not None and dispersed.nav_noise is not None:  # the policy sees the navigation's state;
            seen = disp.observed_state(s, dispersed, control_periods(time, dt), cfg.dispersions)  # the ending and the reward the true one
            obs = observe(seen, dcm_earth_to_body(seen[:, QUAT]), cfg, ref, dry)[0]
        end = classify(s, cos_euler, exhausted, time, cfg)
        mass_rate = flow(thrust, params.exhaust_velocity) if couple is None else flow(thrust, params.exhaust_velocity) + couple[1]
        r_err = 0.0 if ref is None else np.linalg.norm(s[:, POS] - ref[0], axis=1)
        touchdown = (end.outcome == Outcome.LANDED) | (end.outcome == Outcome.HARD_LANDING)
        terms = reward_terms(np.sqrt(np.einsum("ni,ni->n", v_err, v_err)), mass_rate, end.landed, end.failed, cfg.reward,
                             r_err, np.where(touchdown, np.hypot(s[:, 0], s[:, 1]), 0.0))
        reward = sum(terms[k] for k in REWARD_TERMS)
        return s, time, obs, reward, end, terms, mass_rate, thrust
