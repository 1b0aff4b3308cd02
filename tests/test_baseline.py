"""The classical baseline proves the default scenario lands; evaluate's report."""

import json

import numpy as np

from softland import evaluate
from softland.evaluate import baseline_policy, run_episodes, summarize_landings
from softland.stats import wilson_interval


def test_baseline_lands_at_least_99_percent_of_1000(paper):
    rep = summarize_landings(run_episodes(paper, baseline_policy, episodes=1000, seed=0))
    assert rep["episodes"] == 1000
    assert rep["success_rate"] >= 0.99, rep["outcomes"]
    assert rep["touchdown_speed_mps"]["p95"] < paper.limits.touchdown_speed


def test_wilson_interval_known_values():
    lo, hi = wilson_interval(96, 100)
    assert abs(lo - 0.9016) < 1e-3 and abs(hi - 0.9843) < 1e-3
    assert wilson_interval(0, 10)[0] == 0.0 and abs(wilson_interval(10, 10)[1] - 1.0) < 1e-12


def test_evaluate_cli_writes_json(tmp_path, capsys):
    out = tmp_path / "rep.json"
    assert evaluate.main(["--controller", "baseline", "--episodes", "20", "--seed", "3", "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    assert 0.0 <= data["success_rate"] <= 1.0 and data["episodes"] == 20
    assert sum(data["outcomes"].values()) == 20
    for key in ("landing_error_m", "touchdown_speed_mps", "fuel_used_kg", "flight_time_s"):
        assert set(data[key]) >= {"median", "p95"}
    assert "success rate" in capsys.readouterr().out


def test_evaluate_is_reproducible(paper):
    a = run_episodes(paper, baseline_policy, episodes=50, seed=11)
    b = run_episodes(paper, baseline_policy, episodes=50, seed=11)
    np.testing.assert_array_equal(a["landing_error"], b["landing_error"])


def test_trajectories_are_recorded(paper):
    res = run_episodes(paper, baseline_policy, episodes=4, seed=0, record=True)
    traj = res["trajectory_position"]
    assert traj.shape[0] == 4 and traj.shape[2] == 3
    assert np.isfinite(traj[:, 0]).all()
    assert np.isnan(traj[:, -1]).all()  # every lander finished before the last row


def test_each_landers_final_state_is_returned(paper):
    res = run_episodes(paper, baseline_policy, episodes=6, seed=3)
    final = res["final_state"]
    assert final.shape == (6, 14) and np.isfinite(final).all()
    np.testing.assert_array_equal(final[:, 0:3], res["final_position"])
    np.testing.assert_allclose(res["fuel_used"], paper.lander.wet_mass - final[:, 13])
    assert (res["outcome"] == 1).all() and (final[:, 2] < 0).all()  # every one landed: its episode ended below the ground
