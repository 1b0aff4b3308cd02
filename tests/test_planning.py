"""Precision plans solved ahead of need (softland.env.planning): each plan a function of its
lander's start alone, so that a pool of worker processes hands over the very plans a reset would
solve, and a run with plan workers learns the same weights as one without."""

import dataclasses

import numpy as np
import pytest

pytest.importorskip("cvxpy")
pytest.importorskip("clarabel")

from softland.config import ConfigError  # noqa: E402
from softland.env.planning import PlanPool, PlanStart, precision_planner, solve_plan  # noqa: E402
from softland.env.vector import VectorLanderEnv  # noqa: E402
from softland.scenario import SCENARIO_DIR, DispersionConfig, load_scenario  # noqa: E402

PRECISION = load_scenario(SCENARIO_DIR / "precision.yaml")


def _starts(n: int, seed: int) -> list[PlanStart]:
    """The starts of n landers' first episodes, unsolved."""
    env = VectorLanderEnv(n, PRECISION)
    env.draws.seed(seed)
    return env.draws.next_starts(np.arange(n))


def test_a_plan_does_not_depend_on_what_its_planner_solved_before():
    """With cvxpy's default warm start, one Clarabel solver is updated in place and a plan moved by
    up to ~0.1 m with the first problem its process had solved."""
    a, b = _starts(2, seed=1)
    t_final = PRECISION.sim.t_final
    alone = solve_plan(precision_planner(PRECISION), b, t_final)
    after = precision_planner(PRECISION)
    solve_plan(after, a, t_final)
    behind = solve_plan(after, b, t_final)
    for x, y in zip(dataclasses.astuple(alone), dataclasses.astuple(behind)):
        np.testing.assert_array_equal(x, y)


def _fly(planner, steps: int, scenario=PRECISION, memo=None):
    env = VectorLanderEnv(4, scenario, planner=planner, plan_memo=memo)
    env.reset(seed=3)
    actions = np.random.default_rng(0).uniform(-1.0, 1.0, (steps, 4, 6))
    plans, episodes = [], 0
    for a in actions:
        _, _, terminated, truncated, _ = env.step(a)
        episodes += int((terminated | truncated).sum())
        plans.append([x.copy() for x in env.lander.plan])
    return plans, episodes


@pytest.mark.parametrize("scenario", [PRECISION, dataclasses.replace(PRECISION, dispersions=DispersionConfig(wet_mass_pct=5.0))],
                         ids=["nominal", "dispersed mass"])
def test_a_pool_hands_over_the_plans_a_reset_solves_and_expects_every_next_episode(scenario):
    """Random thrust crashes a lander every few steps: each reset's plan must be the one solved
    here, and each (but the first reset's) must have been announced by the reset before it,
    the dispersed initial mass included."""
    here, episodes = _fly(None, 30, scenario)
    pool = PlanPool(scenario, workers=2)
    try:
        there, again = _fly(pool, 30, scenario)
    finally:
        pool.close()
    assert episodes == again and episodes >= 8
    _assert_same_flights(here, there)
    assert pool.unexpected == 4  # the first reset's landers


def _assert_same_flights(here, there):
    for step_here, step_there in zip(here, there, strict=True):
        for a, b in zip(step_here, step_there):
            np.testing.assert_array_equal(a, b)


def test_a_pool_solves_ahead_only_the_plans_its_memo_lacks():
    """Landers whose next plans a memo (a study's plan cache) already holds are not solved ahead again."""
    memo: dict = {}
    here, episodes = _fly(None, 30, memo=memo)
    held = set(memo)
    pool = PlanPool(PRECISION, workers=1)
    submitted = []
    submit = pool._executor.submit
    pool._executor.submit = lambda fn, start: submitted.append(start) or submit(fn, start)
    try:
        there, again = _fly(pool, 30, memo=memo)
    finally:
        pool.close()
    assert episodes == again and episodes >= 8
    _assert_same_flights(here, there)
    assert pool.unexpected == 0  # every plan the flight asked for was in the memo
    assert submitted and {s.key for s in submitted}.isdisjoint(k[1:] for k in held)  # only starts past the first flight's last resets


def _plans_here(starts):
    problem = precision_planner(PRECISION)
    return [solve_plan(problem, s, PRECISION.sim.t_final) for s in starts]


def _assert_same_plans(xs, ys):
    for x, y in zip(xs, ys, strict=True):
        for a, b in zip(dataclasses.astuple(x), dataclasses.astuple(y)):
            np.testing.assert_array_equal(a, b)


def test_a_closed_pool_solves_in_this_process_and_a_copied_env_shares_its_pool():
    import copy

    pool = PlanPool(PRECISION, workers=1)
    pool.close()
    env = VectorLanderEnv(1, PRECISION, planner=pool)
    env.reset(seed=3)
    start = PlanStart(env.state[0, 0:3].copy(), env.state[0, 3:6].copy(), float(env.state[0, 13]))
    _assert_same_plans(pool.solve([start]), _plans_here([start]))
    assert copy.deepcopy(env).planner is pool  # an evaluation's copy (EnvTask) hands plans over by exact start too


def test_a_pool_beyond_its_expectations_drops_only_expectations():
    """More starts than ``pending`` in one expect, then in one solve: the oldest expectations are
    dropped, and a solve never waits on a dropped one."""
    starts = _starts(4, seed=2)
    pool = PlanPool(PRECISION, workers=1, pending=2)
    try:
        pool.expect(starts)
        assert len(pool._expected) == 2
        _assert_same_plans(pool.solve(starts), _plans_here(starts))
        assert pool.unexpected == 2 and not pool._expected
    finally:
        pool.close()


def test_a_pool_survives_ctrl_c_and_solves_here_once_its_workers_are_killed():
    import os
    import signal

    a, b = _starts(2, seed=4)
    pool = PlanPool(PRECISION, workers=1)
    try:
        pool.solve([a])  # starts the worker
        (pid,) = list(pool._executor._processes)
        os.kill(pid, signal.SIGINT)  # a terminal's Ctrl-C reaches the whole process group: the run checkpoints, the workers go on
        _assert_same_plans(pool.solve([b]), _plans_here([b]))
        os.kill(pid, signal.SIGKILL)
        with pytest.warns(RuntimeWarning, match="plan workers stopped"):
            plans = pool.solve([a])
        _assert_same_plans(plans, _plans_here([a]))
    finally:
        pool.close()


def test_retired_landers_leave_no_expectations_behind():
    """An evaluation retires its landers after their first reset: what was expected of their next
    episodes is forgotten at the resets that follow, not solved in vain."""
    pool = PlanPool(PRECISION, workers=1)
    try:
        env = VectorLanderEnv(4, PRECISION, planner=pool)
        env.reset(seed=3)
        assert len(pool._expected) == 4
        env.retire(np.ones(4, dtype=bool))
        ended = np.zeros(4, dtype=bool)
        rng = np.random.default_rng(1)
        while not ended.all():
            _, _, terminated, truncated, _ = env.step(rng.uniform(-1.0, 1.0, (4, 6)))
            ended |= terminated | truncated
        assert not pool._expected
    finally:
        pool.close()


def test_a_pool_of_another_lander_or_no_workers_is_refused():
    other = dataclasses.replace(PRECISION, reference=dataclasses.replace(PRECISION.reference, plan_thrust_margin=(0.12, 0.3)))
    pool = PlanPool(other, workers=1)
    try:
        with pytest.raises(ValueError, match="another lander, gravity, thrust margin or t_final"):
            VectorLanderEnv(1, PRECISION, planner=pool)
    finally:
        pool.close()
    with pytest.raises(ValueError, match="at least one worker"):
        PlanPool(PRECISION, workers=0)


def test_plan_workers_on_a_scenario_without_plans_is_refused_in_one_line():
    from softland.runconfig import load_run_config

    with pytest.raises(ConfigError, match="train.plan_workers.*reference.mode: optimal"):
        load_run_config(algo="sac", overrides=["train.plan_workers=1"])
    assert load_run_config("sac-precision", overrides=["train.plan_workers=1"]).train.plan_workers == 1


def test_a_run_with_plan_workers_learns_the_same_weights(tmp_path, monkeypatch):
    """Four landers under random thrust, then updates: every plan handed over by the worker is the
    plan the reset would have solved, so the buffer, and the weights, are the same. A run that shares
    a plan cache with the first (a study's trial of the same seed) solves none of them again, and
    learns the same weights too."""
    import torch

    from softland.env import planning
    from softland.optimal import PlanCache
    from softland.runconfig import load_run_config
    from softland.trainer import Trainer

    weights, episodes = [], []
    for name, workers in (("w0", 0), ("w1", 1), ("shared", 0)):
        cfg = load_run_config("sac-precision", overrides=[
            "train.total_steps=160", "train.warmup_steps=80", "train.num_envs=4", "train.eval_every=0", "train.selection.mode=last",
            "train.checkpoint_every=0", "agent.hidden=[16, 16]", "agent.batch_size=16", f"train.plan_workers={workers}"])
        if name == "shared":
            monkeypatch.setattr(planning, "solve_plan", lambda *a, **k: pytest.fail("a plan the first run solved was solved again"))
        plans = None if name == "w1" else PlanCache(tmp_path / "plans")
        trainer = Trainer(cfg, tmp_path / name, progress=False, plan_memo=plans)
        pool = trainer.task.planner
        trainer.run()
        if workers:
            assert pool.unexpected == 4  # the first reset's landers: every later plan was solved ahead
        weights.append([p.detach().clone() for m in trainer.agent.modules().values() for p in m.parameters()])
        episodes.append(trainer.episodes)
    assert episodes[0] == episodes[1] == episodes[2] >= 8
    assert len(list((tmp_path / "plans").glob("*.json"))) == episodes[0] + 4  # each episode's plan and the next starts'
    assert all(torch.equal(a, b) for a, b in zip(*weights[:2])) and all(torch.equal(a, b) for a, b in zip(weights[0], weights[2]))


def test_plan_workers_end_with_a_killed_parent(tmp_path):
    """``kill -9`` of a training process must not leave its plan workers solving for nobody."""
    import os
    import signal
    import subprocess
    import sys
    import time
    from pathlib import Path

    script = tmp_path / "parent.py"
    script.write_text(
        "import sys, time\n"
        "from softland.env.planning import PlanPool\n"
        "from softland.scenario import SCENARIO_DIR, load_scenario\n"
        "if __name__ == '__main__':\n"
        "    pool = PlanPool(load_scenario(SCENARIO_DIR / 'precision.yaml'), workers=1)\n"
        "    pool._executor.submit(int).result()\n"  # the worker is up
        "    print(*pool._executor._processes, flush=True)\n"
        "    time.sleep(60)\n")
    root = str(Path(__file__).resolve().parent.parent)
    parent = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, text=True,
                              env={**os.environ, "PYTHONPATH": root})
    worker = int(parent.stdout.readline())
    os.kill(parent.pid, signal.SIGKILL)
    parent.wait()
    deadline = time.monotonic() + 20
    while time.monotonic() < deadline:
        try:
            os.kill(worker, 0)
        except ProcessLookupError:
            return
        time.sleep(0.1)
    os.kill(worker, signal.SIGKILL)
    pytest.fail(f"plan worker {worker} outlived its killed parent by 20 s")
