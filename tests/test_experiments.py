"""The study runner end to end on the --quick profile (the files, not the numbers)."""

import copy
import json
import shutil
from pathlib import Path

import numpy as np
import pytest
import yaml

from softland import experiments
from softland.env.outcome import OUTCOME_NAMES, Outcome
from softland.evaluate import main as evaluate_main

ROOT = Path(__file__).resolve().parent.parent
pytestmark = pytest.mark.xdist_group("quick")  # one worker runs the module-scoped quick study once


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    """The --quick study run once for the tests below: (tmp dir, study mapping, study file, results)."""
    tmp = tmp_path_factory.mktemp("quick")
    study = yaml.safe_load((ROOT / "experiments" / "paper.yaml").read_text())
    study["quick"]["runs_dir"] = str(tmp / "runs")
    study["quick"]["results_dir"] = str(tmp / "results")
    study["workers"] = 2
    exp = tmp / "experiments"
    shutil.copytree(ROOT / "experiments", exp)
    (exp / "paper.yaml").write_text(yaml.safe_dump(study))
    assert experiments.main([str(exp / "paper.yaml"), "--quick", "--no-progress"]) == 0
    return tmp, study, exp / "paper.yaml", tmp / "results"


def test_quick_study_writes_every_table_figure_and_record(quick):
    _, study, _, results = quick
    report = (results / "report.md").read_text()
    for heading in ("Table 5", "Table 2", "Table 3", "Table 4", "Fig. 5", "Fig. 6", "Fig. 7", "Fig. 8"):
        assert heading in report
    for png in ("fig5_rewards.png", "fig5_budget_rewards.png", "fig6_velocity_tracking.png", "fig7_trajectories.png", "fig8_landing_points.png"):
        assert f"]({png})" in report
    for algo in ("ddpg", "td3", "sac"):
        assert (results / "policies" / f"{algo}_seed0.pt").exists()
    assert "| baseline |" in report
    # where the budget rows' training stands: each seed's last episodes' endings, from its log
    stall = [line for line in report.split("## The budget rows: where training stands")[1].split("\n## ")[0].splitlines()
             if line.startswith("| ") and "-budget |" in line]
    assert [line.split(" | ")[0] for line in stall] == ["| sac-budget", "| td3-budget", "| ddpg-budget"]
    for line in stall:
        cells = [c.strip() for c in line.strip("|").split("|")]
        log = np.loadtxt(results / "trials" / f"{cells[0]}-seed0" / "episodes.csv", delimiter=",", skiprows=1, usecols=(2, 4), ndmin=2)
        last = log[-500:]
        assert int(cells[2]) == len(log) and int(cells[3]) == len(last)
        assert [int(c) for c in cells[4].split("/")] == [int((last[:, 1] == code).sum()) for code in OUTCOME_NAMES]
        assert float(cells[5]) == pytest.approx(last[:, 0].mean(), rel=5e-3, abs=0.05)  # as printed, three figures
    records = sorted((results / "trials").glob("*/result.json"))
    assert len(records) == len(study["trials"]) == 19  # 16 learning trials and the three controllers, one seed each
    for p in records:
        assert 0 < json.loads(p.read_text())["result"]["eval_wall_s"] < 600
        assert (p.parent / "eval_trajectories.npz").exists()


def test_the_figures_draw_the_records(quick):
    from softland.report import _load, fig5_training_curves, fig8_landing_points
    from softland.study.config import load_study, plan_trials
    from softland.study.records import finished_results

    _, _, study_path, results = quick
    specs = plan_trials(*load_study(study_path, quick=True))
    done, _ = finished_results(specs)
    data = {r.name: [_load(results / "trials" / f"{r.name}-seed{r.seed}")] for r in done}
    fig8 = fig8_landing_points(data)
    axes = [ax for ax in fig8.axes if ax.get_visible()]
    assert len(axes) == len(data)  # each panel at its own scale, framing its row's touchdowns (below)
    for ax, name in zip(axes, data):
        final, outcome = data[name][0]["final_position"], data[name][0]["outcome"]
        marked = {c.get_label().split(" (")[0]: np.asarray(c.get_offsets()) for c in ax.collections if not c.get_label().startswith("_")}
        for code, label in OUTCOME_NAMES.items():
            m = outcome == code
            if m.any():
                np.testing.assert_allclose(marked[label], final[m, :2])  # every outcome drawn where it ended
            else:
                assert label not in marked
        touchdown = final[(outcome == Outcome.LANDED) | (outcome == Outcome.HARD_LANDING), :2]
        assert (np.abs(touchdown) <= ax.get_xlim()[1]).all()
        if touchdown.size:
            assert ax.get_xlim()[1] <= 1.15 * max(2.0, np.abs(touchdown).max()) + 1e-9  # no wider than they need
        assert ax.get_title().startswith(f"{name}: {int((outcome == Outcome.LANDED).sum())}/{len(outcome)} landed")
    groups = {r.name: [r] for r in done if r.config}
    fig5, unlogged = fig5_training_curves(groups, list(groups), results / "trials")
    assert unlogged == []
    lines = {line.get_label().split(" (")[0]: line for ax in fig5.axes for line in ax.lines}
    assert set(lines) == set(groups)  # every learning row has its curve
    for name, line in lines.items():
        log = np.loadtxt(results / "trials" / f"{name}-seed0" / "episodes.csv", delimiter=",", skiprows=1, usecols=(0, 2), ndmin=2)
        steps, returns = log[:, 0], log[:, 1]
        trailing = np.array([returns[max(0, i - 49): i + 1].mean() for i in range(returns.size)])
        x = line.get_xdata()
        assert x[0] == 0 and x[-1] == steps[-1]  # against env steps
        np.testing.assert_allclose(line.get_ydata(), np.interp(x, steps, trailing), rtol=1e-6)
    # the budget rows as the paper draws Fig. 5: each episode's reward and its 50-episode mean against the episode's number
    from softland.report import PAPER_FIG5, _smooth, fig5_as_printed

    budget = [n for n in groups if n.endswith("-budget")]
    assert budget == ["sac-budget", "td3-budget", "ddpg-budget"]
    panels = [ax for ax in fig5_as_printed(groups, budget, results / "trials").axes if ax.get_visible()]
    for ax, name in zip(panels, budget):
        returns = np.loadtxt(results / "trials" / f"{name}-seed0" / "episodes.csv", delimiter=",", skiprows=1, usecols=(2,), ndmin=1)
        grey, red = ax.lines[0], ax.lines[1]
        np.testing.assert_array_equal(grey.get_xdata(), np.arange(1, returns.size + 1))
        np.testing.assert_allclose(grey.get_ydata(), returns)
        np.testing.assert_allclose(red.get_ydata(), _smooth(returns, 50))
        assert sorted({line.get_ydata()[0] for line in ax.lines[2:]}) == sorted(set(PAPER_FIG5[name.split("-")[0]]))
        assert ax.get_title() == name
    # a row without a training log, alone under its reward, leaves no empty panel: it is named instead
    import dataclasses

    sac = groups["sac"][0]
    ghost = dataclasses.replace(sac, name="ghost", scenario={**sac.scenario, "reward": {**sac.scenario["reward"], "constant": 9.0}})
    fig5, unlogged = fig5_training_curves({**groups, "ghost": [ghost]}, [*groups, "ghost"], results / "trials")
    panels = [ax for ax in fig5.axes if ax.get_visible()]
    rewards = {(json.dumps(g[0].scenario["reward"], sort_keys=True), g[0].scenario["reference"]["mode"]) for g in groups.values()}
    assert unlogged == ["ghost seed 0"] and len(panels) == len(rewards) and all(ax.lines for ax in panels)
    # Fig. 6 draws the rows that flew the constant-v_d test, each with its three components; the rest are named
    from softland.report import fig6_velocity_tracking

    fig6 = fig6_velocity_tracking({r.name: [r] for r in done}, data)
    drawn = [ax for ax in fig6.axes if ax.get_visible()]
    flown = [n for n in data if np.isfinite(data[n][0]["tracking_dv"]).any()]
    assert 0 < len(flown) < len(data)  # the precision rows fly their own plan
    assert [ax.get_title().split(" (")[0] for ax in drawn] == flown and all(len(ax.lines) == 4 for ax in drawn)
    assert all(n in fig6.get_supxlabel() for n in data if n not in flown)


def test_a_rerun_skips_recorded_trials_and_the_records_alone_rebuild_the_report(quick):
    tmp, _, study_path, results = quick
    records = results / "trials"
    report = (results / "report.md").read_text()
    stamp = {p: p.stat().st_mtime_ns for p in [*records.glob("*/result.json"), *results.glob("*.png")]}
    assert experiments.main([str(study_path), "--quick", "--no-progress"]) == 0
    assert stamp == {p: p.stat().st_mtime_ns for p in [*records.glob("*/result.json"), *results.glob("*.png")]}  # figures reused
    shutil.rmtree(tmp / "runs")  # the run directories are scratch
    drawn = (results / "fig8_landing_points.png").read_bytes()
    (results / "fig8_landing_points.png").write_bytes(b"edited by hand")  # a figure that is not the one drawn is drawn again
    assert experiments.main([str(study_path), "--quick", "--no-progress"]) == 0
    assert not (tmp / "runs").exists()
    assert (results / "report.md").read_text() == report
    assert (results / "fig8_landing_points.png").read_bytes()[:8] == drawn[:8] == b"\x89PNG\r\n\x1a\n"


# before the other seeds join: its reports reuse the figures the rerun above drew
def test_the_report_links_the_robustness_table_where_there_is_one(quick):
    _, _, study_path, results = quick
    assert "robustness.md" not in (results / "report.md").read_text()
    (results / "robustness.md").write_text("# Robustness\n")
    try:
        assert experiments.main([str(study_path), "--quick", "--report-only", "--no-progress"]) == 0
        assert "[robustness.md](robustness.md)" in (results / "report.md").read_text()
    finally:
        (results / "robustness.md").unlink()
    assert experiments.main([str(study_path), "--quick", "--report-only", "--no-progress"]) == 0
    assert "robustness.md" not in (results / "report.md").read_text()


def test_other_seeds_join_and_a_stale_record_is_refused(quick, capsys):
    _, study, study_path, results = quick
    records = results / "trials"
    assert experiments.main([str(study_path), "--quick", "--seeds", "7", "--trials", "sac", "--no-progress"]) == 0
    assert sorted(p.parent.name for p in records.glob("*seed7/result.json")) == ["sac-seed7"]
    table5 = json.loads((results / "table5.json").read_text())
    assert {"sac_seed0", "sac_seed7", "td3_seed0", "ddpg_seed0", "baseline_seed0"} <= set(table5)
    assert "| sac | 0, 7 |" in (results / "report.md").read_text()
    # a record made with another config is an error that names the key, and nothing is overwritten
    changed = copy.deepcopy(study)
    next(t for t in changed["trials"] if t["name"] == "sac")["overrides"] = ["agent.gamma=0.98"]
    stale = study_path.with_name("stale.yaml")
    stale.write_text(yaml.safe_dump(changed))
    before = (results / "report.md").read_text()
    assert experiments.main([str(stale), "--quick", "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "sac-seed0" in err and "agent.gamma: 0.99 -> 0.98" in err
    assert (results / "report.md").read_text() == before
    # a record beside another policy than the one it was made with is refused the same way
    policy = results / "policies" / "sac_seed0.pt"
    kept = policy.read_bytes()
    policy.write_bytes((results / "policies" / "td3_seed0.pt").read_bytes())
    assert experiments.main([str(study_path), "--quick", "--no-progress"]) == 2
    assert "not the policy it was made with" in capsys.readouterr().err
    policy.write_bytes(kept)
    # the committed-policy path: evaluate straight from a policy file
    out = results.parent / "eval.json"
    assert evaluate_main(["--policy", str(results / "policies" / "sac_seed0.pt"), "--episodes", "5", "--json", str(out)]) == 0
    assert json.loads(out.read_text())["episodes"] == 5


def test_a_controller_record_made_with_other_gains_is_refused(quick, monkeypatch):
    """A classical trial's record keeps the gains it was flown with: the same controller with other gains is
    another trial, and its record is refused, naming the gains."""
    import softland.evaluate
    from softland.study.config import load_study, plan_trials
    from softland.study.records import StaleRecordError, load_record

    _, _, study_path, _ = quick
    study, base = load_study(study_path, quick=True)
    spec = next(s for s in plan_trials(study, base) if s.controller == "baseline")
    assert load_record(spec).name == "baseline"
    gains = softland.evaluate.controller_gains
    monkeypatch.setattr(softland.evaluate, "controller_gains", lambda name: {**gains(name), "velocity_vertical": 2.0})
    with pytest.raises(StaleRecordError, match=r"gains: .*'velocity_vertical': 1.0.* -> .*'velocity_vertical': 2.0"):
        load_record(spec)


def _committed_rows() -> list[str]:
    table = ROOT / "results" / "table5.json"
    rows = json.loads(table.read_text()) if table.exists() else {}
    return [key for key, row in rows.items() if row["policy"] is not None]


def _committed_groups() -> list[tuple[str, ...]]:
    """One test a policy, so the two workers share them; the precision rows' policies together,
    so that their landers' plans (the same task, the same landers) are solved once (``plan_memo``)."""
    keys = _committed_rows()
    precision = tuple(k for k in keys if "-precision" in k.rsplit("_seed", 1)[0])  # sac-precision, sac-precision-fast, ...
    return [(k,) for k in keys if k not in precision] + ([precision] if precision else [])


REFLOWN = 25  # of each row's 100 Table 5 landers: the first ones, which start where they started in the batch of 100


def _recorded_outcomes(key: str) -> np.ndarray:
    name, seed = key.rsplit("_seed", 1)
    return np.load(ROOT / "results" / "trials" / f"{name}-seed{seed}" / "eval_trajectories.npz")["outcome"]


@pytest.mark.parametrize("keys", _committed_groups(), ids=lambda keys: keys[0] if len(keys) == 1 else "precision-rows")
def test_committed_policies_land_each_lander_as_their_records_say(keys):
    """Each committed policy flown again on the first Table 5 landers lands the landers its trial
    record says it landed, and the record's 100 outcomes are the table's counts.

    Same machine and batch size, same outcomes; across batch sizes and CPUs (AVX2 or AVX-512
    kernels in torch and numpy) the last bits of the network outputs differ, and a chaotic policy
    may flip a borderline lander between failure modes (seen: 4 of these 25 landers between
    attitude crash, hard landing and timeout for the paper-faithful DDPG, flown 25 rather than 100
    at a time). So at most 2 of the 25 may land or fail otherwise, and each failure mode's count
    stays within 5 (docs/reproducibility.md).
    """
    from softland.evaluate import run_episodes
    from softland.policy import load_policy

    table, memo = json.loads((ROOT / "results" / "table5.json").read_text()), {}
    for key in keys:
        row, recorded = table[key], _recorded_outcomes(key)
        counts = {label: int((recorded == code).sum()) for code, label in OUTCOME_NAMES.items()}
        assert recorded.size == row["episodes"] and counts == row["outcomes"], (key, counts, row["outcomes"])
        policy = load_policy(ROOT / "results" / row["policy"])
        if policy.scenario.reference.mode == "optimal":
            pytest.importorskip("cvxpy")
        now = run_episodes(policy.scenario, lambda env, p=policy: p, REFLOWN, row["eval_seed"], plan_memo=memo)["outcome"]
        then = recorded[:REFLOWN]
        landed_now, landed_then = now == Outcome.LANDED, then == Outcome.LANDED
        assert (landed_now != landed_then).sum() <= 2, (key, now, then)
        assert all(abs(int((now == code).sum()) - int((then == code).sum())) <= 5 for code in OUTCOME_NAMES), (key, now, then)


def test_every_committed_learning_row_has_its_policies():
    keys = _committed_rows()
    assert len(keys) >= 16 and all((ROOT / "results" / "policies" / f"{k}.pt").exists() for k in keys)


def test_controller_trials_take_env_overrides_only(tmp_path):
    import pytest

    from softland.config import ConfigError
    from softland.study.config import load_study, plan_trials

    study = {"trials": [{"name": "base-fast", "controller": "baseline", "overrides": ["env.reference.r1=[0.0, 0.0, -100.0]"]}],
             "seeds": [0, 1], "name": "t"}
    path = tmp_path / "study.yaml"
    path.write_text(yaml.safe_dump(study))
    specs = plan_trials(*load_study(path))
    assert len(specs) == 1 and specs[0].config is None  # a controller is flown once, not per seed
    assert specs[0].scenario["reference"]["r1"] == [0.0, 0.0, -100.0]
    study["trials"][0]["overrides"] = ["agent.batch_size=3"]
    path.write_text(yaml.safe_dump(study))
    with pytest.raises(ConfigError, match="only env"):
        plan_trials(*load_study(path))


def test_a_training_log_without_a_finished_episode_draws_no_curve_and_no_crash(tmp_path):
    from types import SimpleNamespace

    from softland.config import to_dict
    from softland.report import fig5_training_curves
    from softland.scenario import ScenarioConfig

    (tmp_path / "short-seed0").mkdir()
    (tmp_path / "short-seed0" / "episodes.csv").write_text("step,episode,return,length,outcome\n")
    groups = {"short": [SimpleNamespace(seed=0, scenario=to_dict(ScenarioConfig()))]}
    fig, unlogged = fig5_training_curves(groups, ["short"], tmp_path)
    assert unlogged == [] and not any(ax.lines for ax in fig.axes)
