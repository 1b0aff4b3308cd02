"""The classical fuel-optimal controller: the convex descent plan of :mod:`softland.optimal`,
re-solved from the current state every ``replan_s`` seconds (model-predictive), flown by the
same thrust-vector control as the baseline. It is the strong classical row the learned
policies are measured against (needs the ``optimal`` extra).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from softland.control.attitude import ThrustVectorControl
from softland.control.privileged import Privileged
from softland.env.truth import Truth
from softland.env.vector import VectorLanderEnv
from softland.optimal import Plan, PlanSettings, flight_plan_problem
from softland.sim.dynamics import MASS, POS, VEL


@dataclass(frozen=True)
class LcvxSettings:
    plan: PlanSettings = PlanSettings(touchdown_speed=1.0)  # slower than the precision task's 1.3 m/s: 39/40 against 37/40
    replan_s: float = 1.0  # seconds between re-solves
    final_s: float = 2.0  # no re-solve with less time to go: the last plan is flown to the end
    position_gain: float = 0.3  # 1/s^2, tracking of the plan between re-solves
    velocity_gain: float = 1.0  # 1/s
    bandwidth: float = 3.0  # rad/s, attitude loop


class LcvxController(Privileged):
    """``controller(obs, truth) -> action (N, 6)`` for the landers of a :class:`VectorLanderEnv`, planning from the true state."""

    VERSION = 1  # of its flight for the same gains; records keep it: bump when the same gains fly otherwise

    def __init__(self, env: VectorLanderEnv, settings: LcvxSettings | None = None):
        self.gravity, self.cfg = env.params.gravity, settings or LcvxSettings()
        c = self.cfg
        self.problem = flight_plan_problem(env.scenario, c.plan)
        self.attitude = ThrustVectorControl(env, c.bandwidth)
        n = env.num_envs
        self.plans: list[Plan | None] = [None] * n
        self.plan_time = np.zeros(n)  # env time at which each plan starts
        self.retired = np.zeros(n, dtype=bool)  # landers whose flights no longer matter: no more solves

    def retire(self, mask: np.ndarray) -> None:
        self.retired = mask.copy()

    def _replan(self, i: int, s: np.ndarray, t: float, fresh: bool) -> None:
        """A new plan for lander i in state ``s``: over the final time for a new episode, else for the time left."""
        old = self.plans[i]
        if fresh or old is None:
            self.plans[i], self.plan_time[i] = self.problem.solve_free_time(s[POS], s[VEL], s[MASS]), t
            return
        t_go = old.final_time - (t - self.plan_time[i])
        if t_go < self.cfg.final_s:
            return  # the last plan is flown to the end
        plan = self.problem.solve(s[POS], s[VEL], s[MASS], t_go) or self.problem.solve_free_time(s[POS], s[VEL], s[MASS])
        if plan is not None:
            self.plans[i], self.plan_time[i] = plan, t

    def __call__(self, obs: np.ndarray, truth: Truth) -> np.ndarray:
        c = self.cfg
        s, time = truth.state, truth.time
        g = np.array([0.0, 0.0, self.gravity])
        force = np.empty((len(time), 3))
        for i in range(len(time)):
            fresh = truth.episode_start[i]
            if self.retired[i]:
                self.plans[i] = None
            elif fresh or time[i] - self.plan_time[i] >= c.replan_s - 1e-9:
                self._replan(i, s[i], float(time[i]), fresh)
            plan, m = self.plans[i], s[i, MASS]
            if plan is None:  # no feasible plan: brake towards the touchdown speed straight down
                force[i] = m * (g + c.velocity_gain * (np.array([0.0, 0.0, -c.plan.touchdown_speed]) - s[i, VEL]))
                continue
            tau = time[i] - self.plan_time[i]
            if tau >= plan.final_time:  # past the plan: descend at the touchdown speed
                target_r, target_v, u = plan.position[-1], plan.velocity[-1], np.zeros(3)
            else:
                target_r = np.array([np.interp(tau, plan.t, plan.position[:, k]) for k in range(3)])
                target_v = np.array([np.interp(tau, plan.t, plan.velocity[:, k]) for k in range(3)])
                u = plan.thrust_at(tau) / m
            fb = c.position_gain * (target_r - s[i, POS]) + c.velocity_gain * (target_v - s[i, VEL])
            force[i] = m * (u + fb) if tau < plan.final_time else m * (g + fb)
        return self.attitude(force, truth)
