"""What a lander with a thruster off can still do (softland.analysis.engine_out), its allocation
(softland.control.allocation), and the robustness table."""

import dataclasses
import json
import math

import numpy as np
import pytest

pytest.importorskip("cvxpy")

from softland.analysis.engine_out import balanced_thrust_range, vertical_landing_possible  # noqa: E402
from softland.control.allocation import FailedThrusterAllocation  # noqa: E402
from softland.env.outcome import Outcome  # noqa: E402
from softland.env.vector import VectorLanderEnv  # noqa: E402
from softland.scenario import DispersionConfig, EngineOutConfig  # noqa: E402
from softland.sim.thrusters import force_matrix, torque_matrix  # noqa: E402


def test_balanced_band_by_hand(paper):
    lander = paper.lander
    c = math.cos(math.radians(lander.cant_deg))
    assert balanced_thrust_range(lander, None) == pytest.approx((6 * 1080 * c, 6 * 2880 * c), rel=1e-6)
    # thruster j off: the opposite one at T_min, the far pair at s, the near pair at s + T_min
    # (zero torque); s from T_min to T_max - T_min gives sum(T) = 4 s + 3 T_min
    for j in range(6):
        lo, hi = balanced_thrust_range(lander, j)
        assert lo == pytest.approx(7 * 1080 * c, rel=1e-6) and hi == pytest.approx((4 * 1800 + 3 * 1080) * c, rel=1e-6)
    assert lo > lander.wet_mass * paper.world.gravity  # a thruster off: the least balanced thrust outweighs the full lander


def test_allocation_over_five_thrusters(paper):
    lander = paper.lander
    alloc = FailedThrusterAllocation(lander)
    G, F = torque_matrix(lander)[:2], force_matrix(lander)[2]
    rng = np.random.default_rng(0)
    n = 60
    failed = rng.integers(0, 6, n)
    torque = rng.uniform(-200, 200, (n, 2))
    torque[:20] = 0.0
    axial = rng.uniform(7000, 9000, n)
    thrust = alloc(torque, axial, failed)
    assert (thrust[np.arange(n), failed] == 0).all()
    working = np.ones((n, 6), dtype=bool)
    working[np.arange(n), failed] = False
    assert (thrust[working] >= lander.t_min - 1e-9).all() and (thrust[working] <= lander.t_max + 1e-9).all()
    np.testing.assert_allclose(thrust[:20] @ G.T, 0.0, atol=1e-6)  # upright: no torque
    np.testing.assert_allclose(thrust[:20] @ F, axial[:20], rtol=1e-9)
    achieved = thrust @ G.T
    assert np.median(np.abs(achieved[20:] - torque[20:])) < 20.0  # the torque is met where the bounds allow


def test_vertical_envelope_by_hand():
    band, g = (6736.0, 9302.0), 3.7114
    args = dict(thrust_range=band, gravity=g, max_tilt_deg=25.0, touchdown_speed=2.0)
    # needs 0.48-0.5 m/s^2: within [6736 cos 25 / 1500 - g, 9302 / 1500 - g] = [0.36, 2.49]
    assert vertical_landing_possible(100.0, 10.0, 1500.0, **args)
    assert not vertical_landing_possible(100.0, 30.0, 1500.0, **args)  # needs 4.5 m/s^2: crashes
    assert not vertical_landing_possible(100.0, 2.0, 1500.0, **args)  # needs <= 0.02: stops above the ground
    np.testing.assert_array_equal(vertical_landing_possible(np.array([100.0, 100.0]), np.array([10.0, 30.0]), 1500.0, **args), [True, False])


def test_the_baseline_keeps_its_attitude_with_a_known_failed_thruster(paper):
    from softland.control.baseline import BaselineController
    from softland.control.recovery import recovering

    scenario = dataclasses.replace(paper, dispersions=DispersionConfig(engine_out=EngineOutConfig(probability=1.0, time=(5.0, 20.0))))
    env = VectorLanderEnv(40, scenario)
    policy = recovering(BaselineController)(env)  # told of the failure: five-thruster allocation and the recovery guidance
    obs, info = env.reset(seed=3)
    done, outcome = np.zeros(40, dtype=bool), np.zeros(40, dtype=int)
    while not done.all():
        obs, _, term, trunc, info = env.step(policy(obs, info["truth"]))
        new = (term | trunc) & ~done
        outcome[new] = info["outcome"][new]
        done |= new
    assert (outcome != Outcome.ATTITUDE_CRASH).all()  # without the five-thruster allocation every one tumbles


def test_robustness_table_writes_and_resumes(tmp_path, capsys):
    from softland.robustness import main

    args = ["--rows", "baseline", "--landers", "12", "--together", "16", "--results", str(tmp_path)]
    assert main(args) == 0
    table = (tmp_path / "robustness.md").read_text()
    assert "| baseline | " in table and "engine out" in table and (tmp_path / "robustness_engine_out.png").exists()
    cells = sorted((tmp_path / "robustness").glob("*.json"))
    assert len(cells) == 15  # nominal, 8 single keys of nominal.yaml, engine-out as flown and with the recovery, together, its two delays, harsh
    together = json.loads((tmp_path / "robustness" / "baseline__together__16.json").read_text())["result"]
    assert together["episodes"] == 16 and len(together["outcome"]) == 16
    out = json.loads((tmp_path / "robustness" / "baseline__engine_out__12.json").read_text())["result"]
    assert ("| engine out | engine out in flight | engine out landable | recovery in flight | recovery landable | together | "
            "together delay 1 | together delay 2 | harsh |") in table
    assert f"] of {out['in_flight'].count('1')}<br>" in table and f"] of {out['landable'].count('1')}<br>" in table
    capsys.readouterr()
    assert main(args) == 0  # every cell cached: nothing flown again
    assert "% of" not in capsys.readouterr().out
    assert main(["--rows", "nope", "--results", str(tmp_path)]) == 2


def test_a_failure_counted_after_touchdown_left_the_flight_exactly_nominal(tmp_path):
    """The in-flight record of an engine-out cell: a lander whose failure it counts as after
    touchdown flies its nominal flight (to rounding) (the thruster never went off), and one counted in
    flight does not (its thruster went off for at least one control period)."""
    import dataclasses

    from softland.evaluate import baseline_policy, run_episodes
    from softland.robustness import SEED, fly_cell
    from softland.scenario import load_scenario

    # failures drawn about the baseline's touchdown (~44 s): of these 30 landers one fails inside its last control period
    late = dataclasses.replace(DispersionConfig(), engine_out=EngineOutConfig(probability=1.0, time=(43.0, 45.0), mode="off"))
    cell = fly_cell("baseline", "engine_out", late, 30, tmp_path, load_scenario())
    flying = np.array([c == "1" for c in cell["in_flight"]])
    assert flying.any() and not flying.all()
    nominal = run_episodes(load_scenario(), baseline_policy, 30, SEED)
    failed = run_episodes(dataclasses.replace(load_scenario(), dispersions=late), baseline_policy, 30, SEED)
    assert (failed["fail_time"] < failed["flight_time"]).sum() == flying.sum() + 1  # where "before the end" would be one too many
    # to rounding: the recovery's copy of the batch's force array (for the landers already out) moves the others by ~1e-16 m
    same = np.all(np.abs(nominal["final_position"] - failed["final_position"]) < 1e-9, axis=1)
    np.testing.assert_array_equal(same, ~flying)


def test_the_robust_precision_rows_committed_together_cell_is_reproduced():
    """results/robustness.md's sac-precision-robust row under everything together: its three seeds
    flown again on the first landers of the cell land as the committed cell records, within the
    outcome tolerance of docs/reproducibility.md (level 3: landed within 2, each failure within 5)."""
    import json
    from pathlib import Path

    from softland.robustness import fly_cell
    from softland.scenario import load_dispersions

    root = Path(__file__).resolve().parents[1] / "results"
    committed = json.loads((root / "robustness" / "sac-precision-robust__together__10000.json").read_text())["result"]
    campaign = load_dispersions(root.parent / "experiments" / "dispersions" / "nominal.yaml")
    again = fly_cell("sac-precision-robust", "together", campaign, 10, root / "policies", None, plan_memo={})
    assert again["fliers"] == committed["fliers"] == 3
    expected = "".join(committed["outcome"][k * 10000 : k * 10000 + 10] for k in range(3))
    assert len(set(expected)) > 1  # landings and failures both
    for digit in set(expected) | set(again["outcome"]):
        tolerance = 2 if digit == str(int(Outcome.LANDED)) else 5
        assert abs(again["outcome"].count(digit) - expected.count(digit)) <= tolerance, (digit, again["outcome"], expected)


def test_a_cells_landings_of_its_landable_landers_by_hand():
    from softland.robustness import of_landable

    landed, hard = str(int(Outcome.LANDED)), str(int(Outcome.HARD_LANDING))
    cell = {"outcome": landed + hard + hard + landed + landed + landed}  # two fliers on the same three landers
    assert of_landable(cell, "101") == "<br>75.0% of 2 landable"  # landers 0 and 2: 3 of their 4 flights landed
    assert of_landable(cell, "111") == ""  # every lander landable: the share above says it
    assert of_landable(cell, "000") == "<br>none landable"


def test_no_lander_the_yaw_ceiling_calls_unlandable_lands_in_any_committed_cell(monkeypatch):
    """The committed landable records (results/robustness/landable/) against every committed cell they
    count: a lander that cannot touch down within the rate limit whatever the controller never
    landed, in any row. The records must answer for the committed policies and campaign: the
    analysis is patched to fail."""
    import argparse
    from pathlib import Path

    from softland import robustness
    from softland.scenario import load_dispersions

    def unavailable(*_):
        raise AssertionError("a committed landable record is missing or stale")

    monkeypatch.setattr(robustness, "yaw_landable", unavailable)
    root = Path(__file__).resolve().parents[1] / "results"
    args = argparse.Namespace(results=root, rows=list(robustness.DEFAULT_ROWS), landers=1000, together=10000)
    cols = robustness.columns(load_dispersions(root.parent / "experiments" / "dispersions" / "nominal.yaml"))
    landable = robustness._landable(args, cols, root / "policies")
    counted = 0
    for (row, column), flags in landable.items():
        if "0" not in flags:
            continue
        n = len(flags)
        cell = json.loads((root / "robustness" / f"{row}__{column}__{n}.json").read_text())["result"]
        outcome = np.array([int(o) for o in cell["outcome"]]).reshape(-1, n)
        unlandable = np.array([f == "0" for f in flags])
        assert not (outcome[:, unlandable] == Outcome.LANDED).any(), (row, column)
        counted += int(unlandable.sum()) * outcome.shape[0]
    # 113, 1,137, 118, 118 and 204 unlandable landers of the misalignment, together, its two delay and harsh columns, times 35 fliers
    assert counted == 59150
