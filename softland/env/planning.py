"""Each lander's precision plan (``reference.mode: optimal``): the fuel-optimal descent from its
initial state (:func:`softland.optimal.flight_plan_problem`), solved in this process when a reset
asks for it (:class:`Planner`), or ahead of need in worker processes (:class:`PlanPool`).

A plan costs about 140 ms of CPU (a search over the final time of some 18 convex solves), and a
lander that crashes within a second of its reset asks for a new one. A pool solves each lander's
*next* plan while it flies its current episode: the env knows the next initial state at a reset,
since it draws it from a copy of the lander's generator. A plan is handed over only for exactly
the initial state and mass it was solved for, and the worker's solve is the same function of
them, so a run flies the same plans, and learns the same weights, with and without a pool.
"""

from __future__ import annotations

import multiprocessing
import signal
import warnings
import weakref
from collections import OrderedDict
from concurrent.futures import Future, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from typing import NamedTuple

import numpy as np

from softland.env.reference import PlanReference
from softland.optimal import FuelOptimalDescent, Plan, PlanSettings, flight_plan_problem, plan_inputs
from softland.scenario import ScenarioConfig
from softland.workers import end_with_parent


class PlanStart(NamedTuple):
    """Where a plan starts: a lander's initial position, velocity (m, m/s) and mass (kg)."""

    position: np.ndarray
    velocity: np.ndarray
    mass: float

    @property
    def key(self) -> tuple[bytes, float]:
        return np.concatenate([self.position, self.velocity]).tobytes(), float(self.mass)


def precision_planner(scenario: ScenarioConfig) -> FuelOptimalDescent:
    """The descent problem of the precision task's reference: the flight plan with the scenario's thrust margin."""
    return flight_plan_problem(scenario, PlanSettings(thrust_margin=scenario.reference.plan_thrust_margin))


def solve_plan(problem: FuelOptimalDescent, start: PlanStart, t_final: float) -> Plan | None:
    """The plan of one lander: the optimum over final times up to the episode's limit; None where none is feasible."""
    return problem.solve_free_time(start.position, start.velocity, start.mass, (2.0, t_final), grid=8, tol=0.2)


class Planner:
    """Plans solved in this process, one after another, when a reset asks for them."""

    solves_ahead = False  # whether :meth:`expect` does anything: the env skips drawing next starts where not

    def __init__(self, scenario: ScenarioConfig):
        self.inputs = plan_inputs(scenario)  # what every plan it solves depends on besides its start
        self.problem = precision_planner(scenario)
        self.t_final = scenario.sim.t_final

    def solve(self, starts: list[PlanStart]) -> list[Plan | None]:
        return [solve_plan(self.problem, s, self.t_final) for s in starts]

    def expect(self, starts: list[PlanStart]) -> None:
        """A hint: these plans will be asked for soon. Here: nothing to do until they are."""

    def forget(self, keys) -> None:
        """Of the expected plans, those (by :attr:`PlanStart.key`) that will not be asked for."""

    def close(self) -> None:
        pass


class PlanPool(Planner):
    """Plans solved in ``workers`` processes: those that are expected, while their landers still fly
    their current episodes, and those asked for, side by side. At most ``pending`` expected plans
    wait at once; beyond that the oldest expectation is dropped. Where the workers are gone (one
    killed, say), it warns once and solves here: the same plans."""

    solves_ahead = True

    def __init__(self, scenario: ScenarioConfig, workers: int, pending: int = 4096):
        if not isinstance(workers, int) or workers < 1:
            raise ValueError(f"a plan pool needs at least one worker, got {workers!r}")
        if not isinstance(pending, int) or pending < 1:
            raise ValueError(f"a plan pool keeps at least one expected plan, got pending={pending!r}")
        super().__init__(scenario)
        # spawn, not fork: the parent may hold torch's threads, which a forked child cannot use
        self._executor = ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn"),
                                             initializer=_start_worker, initargs=(scenario,))
        # a pool nobody closed is shut down when it is collected, its queue dropped (not drained at exit)
        self._finalizer = weakref.finalize(self, self._executor.shutdown, wait=False, cancel_futures=True)
        self._expected: OrderedDict[tuple, Future] = OrderedDict()
        self._limit = pending
        self._closed = False
        self.unexpected = 0  # plans asked for that no expect() announced: each costs its lander a wait

    def expect(self, starts: list[PlanStart]) -> None:
        if self._closed:
            return
        try:
            for s in starts:
                if s.key not in self._expected:
                    self._expected[s.key] = self._executor.submit(_solve_in_worker, s)
        except BrokenProcessPool as e:
            self._broken(e)
            return
        while len(self._expected) > self._limit:
            self._expected.popitem(last=False)[1].cancel()

    def forget(self, keys) -> None:
        """Expectations that will not be asked for (their landers retired or started elsewhere)."""
        for key in keys:
            future = self._expected.pop(key, None)
            if future is not None:
                future.cancel()

    def solve(self, starts: list[PlanStart]) -> list[Plan | None]:
        if self._closed:  # after its run, or without workers: the env still flies, solving here
            return super().solve(starts)
        try:
            futures = []
            for s in starts:  # all in flight before the first wait
                future = self._expected.pop(s.key, None)
                if future is None or future.cancelled():
                    self.unexpected += 1
                    future = self._executor.submit(_solve_in_worker, s)
                futures.append(future)
            return [f.result() for f in futures]
        except BrokenProcessPool as e:
            self._broken(e)
            return super().solve(starts)

    def _broken(self, error: Exception) -> None:
        warnings.warn(f"the plan workers stopped ({error}); solving the plans in this process from now on", RuntimeWarning, stacklevel=3)
        self.close()

    def __deepcopy__(self, memo):
        return self  # a copy of an env (an evaluation's) shares its pool: plans are handed over by exact start

    def close(self) -> None:
        self._closed = True
        self._expected.clear()
        self._finalizer()


_worker_problem: tuple[FuelOptimalDescent, float] | None = None  # a worker process's own problem, built once


class PlanTrack:
    """``reference.mode: optimal``: the reset layer that gives each lander the plan of its episode
    (the ``plan`` of the env's :class:`~softland.env.state.LanderState`), solved from its initial
    state when its episode starts, or taken from ``memo`` (plans by their inputs and start, shared by
    envs that fly the same landers); and the planner told where the next episodes will start."""

    def __init__(self, scenario: ScenarioConfig, num_envs: int, planner: Planner | None = None, memo: dict | None = None):
        self.key = plan_inputs(scenario)  # with the initial state: what a plan depends on
        if planner is not None and planner.inputs != self.key:
            raise ValueError("the planner given solves the plans of another lander, gravity, thrust margin or t_final than this env's scenario")
        self.planner = planner if planner is not None else Planner(scenario)
        self.memo, self.num_envs = memo, num_envs
        self.descent = -self.planner.problem.v_target[2]  # past a plan's end the lander goes on down at this rate
        self._announced: dict[int, tuple] = {}  # lander -> the start of its next episode, as told to the planner

    def start(self, plan: PlanReference | None, idx: np.ndarray, starts: list[PlanStart], retired: np.ndarray,
              next_starts) -> PlanReference:
        """``plan`` (made on first use) with the plans of the episodes that landers ``idx`` start from
        ``starts`` written in; ``retired`` landers fly the straight descent instead. ``next_starts(idx)``:
        where those landers' next episodes will start."""
        if plan is None:
            k = self.planner.problem.nodes + 1
            plan = PlanReference(np.zeros(self.num_envs), *(np.zeros((self.num_envs, k, 3)) for _ in range(3)))
        plan.final_time[idx[retired[idx]]] = 0.0  # the straight descent past a plan's end
        everyone, flying = idx, ~retired[idx]
        idx, starts = idx[flying], [s for s, f in zip(starts, flying) if f]
        keys = [(self.key, *start.key) for start in starts]  # the memo's key: the plan's inputs and its start
        plans = [self.memo.get(key) if self.memo is not None else None for key in keys]
        unsolved = [j for j, p in enumerate(plans) if p is None]
        solved = self.planner.solve([starts[j] for j in unsolved]) if unsolved else []
        for j, p in zip(unsolved, solved):
            plans[j] = p
            if self.memo is not None and p is not None:
                self.memo[keys[j]] = p
        for i, p in zip(idx, plans):
            if p is None:  # no feasible plan: the same
                plan.final_time[i] = 0.0
                continue
            plan.final_time[i] = p.final_time
            plan.position[i], plan.velocity[i], plan.acceleration[i] = p.position, p.velocity, p.acceleration
        if self.planner.solves_ahead:
            # what these landers were expected to start from and did not (retired, or rounded otherwise)
            self.planner.forget([self._announced.pop(i) for i in everyone if i in self._announced])
            ahead = [(i, start) for i, start in zip(idx, next_starts(idx))  # not those whose plans the memo holds
                     if self.memo is None or self.memo.get((self.key, *start.key)) is None]
            self.planner.expect([start for _, start in ahead])
            self._announced.update((i, start.key) for i, start in ahead)
        return plan

    def forget_announced(self) -> None:
        """The next starts told so far are no longer expected (another state was loaded)."""
        if self._announced:
            self.planner.forget(self._announced.values())
            self._announced = {}


def _start_worker(scenario: ScenarioConfig) -> None:
    global _worker_problem
    end_with_parent()
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C stops the run at a checkpoint: the parent's to handle, not the workers'
    _worker_problem = (precision_planner(scenario), scenario.sim.t_final)


def _solve_in_worker(start: PlanStart) -> Plan | None:
    problem, t_final = _worker_problem
    return solve_plan(problem, start, t_final)
