"""The study runner end to end on the --quick profile (the files, not the numbers)."""

import json
import shutil
from pathlib import Path

import yaml

from softland import experiments
from softland.evaluate import main as evaluate_main

ROOT = Path(__file__).resolve().parent.parent


def test_quick_study_produces_every_table_and_figure(tmp_path, capsys):
    study = yaml.safe_load((ROOT / "experiments" / "paper.yaml").read_text())
    study["quick"]["runs_dir"] = str(tmp_path / "runs")
    study["quick"]["results_dir"] = str(tmp_path / "results")
    study["workers"] = 2
    exp = tmp_path / "experiments"
    shutil.copytree(ROOT / "experiments", exp)
    (exp / "paper.yaml").write_text(yaml.safe_dump(study))
    assert experiments.main([str(exp / "paper.yaml"), "--quick", "--no-progress"]) == 0
    results = tmp_path / "results"
    report = (results / "report.md").read_text()
    for heading in ("Table 5", "Table 2", "Table 3", "Table 4", "Fig. 5", "Fig. 6", "Fig. 7", "Fig. 8"):
        assert heading in report
    for png in ("fig5_rewards.png", "fig6_velocity_tracking.png", "fig7_trajectories.png", "fig8_landing_points.png"):
        assert (results / png).stat().st_size > 1000
        assert f"]({png})" in report
    for algo in ("ddpg", "td3", "sac"):
        policy = results / "policies" / f"{algo}_seed0.pt"
        assert policy.exists()
    assert "| baseline |" in report
    # every trial leaves a record under results/trials; a rerun skips every recorded trial
    records = results / "trials"
    stamp = {p: p.stat().st_mtime for p in records.glob("*/result.json")}
    assert len(stamp) == 7  # 6 learning trials and the baseline, one seed each
    for p in stamp:
        assert 0 < json.loads(p.read_text())["eval_wall_s"] < 600
        assert (p.parent / "eval_trajectories.npz").exists()
    assert experiments.main([str(exp / "paper.yaml"), "--quick", "--no-progress"]) == 0
    assert stamp == {p: p.stat().st_mtime for p in records.glob("*/result.json")}
    # the records alone rebuild the same report: the run directories are scratch
    shutil.rmtree(tmp_path / "runs")
    assert experiments.main([str(exp / "paper.yaml"), "--quick", "--no-progress"]) == 0
    assert not (tmp_path / "runs").exists()
    assert (results / "report.md").read_text() == report
    # a run restricted to other seeds trains only those, and its report keeps the finished seed-0 rows
    assert experiments.main([str(exp / "paper.yaml"), "--quick", "--seeds", "7", "--trials", "sac", "--no-progress"]) == 0
    assert sorted(p.parent.name for p in records.glob("*seed7/result.json")) == ["sac-seed7"]
    table5 = json.loads((results / "table5.json").read_text())
    assert {"sac_seed0", "sac_seed7", "td3_seed0", "ddpg_seed0", "baseline_seed0"} <= set(table5)
    assert "| sac | 0, 7 |" in (results / "report.md").read_text()
    # a record made with another config is an error that names the key, and nothing is overwritten
    sac = next(t for t in study["trials"] if t["name"] == "sac")
    sac["overrides"] = ["agent.gamma=0.98"]
    (exp / "paper.yaml").write_text(yaml.safe_dump(study))
    before = (results / "report.md").read_text()
    assert experiments.main([str(exp / "paper.yaml"), "--quick", "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "sac-seed0" in err and "agent.gamma: 0.99 -> 0.98" in err
    assert (results / "report.md").read_text() == before
    # the committed-policy path: evaluate straight from a policy file
    out = tmp_path / "eval.json"
    assert evaluate_main(["--policy", str(results / "policies" / "sac_seed0.pt"), "--episodes", "5", "--json", str(out)]) == 0
    assert json.loads(out.read_text())["episodes"] == 5


def test_committed_policies_reproduce_the_committed_table5():
    """Re-evaluating each committed policy on the report's landers gives the report's counts.

    Same machine, same counts; across CPUs (AVX2 or AVX-512 kernels in torch and numpy) the
    last bits of the network outputs differ, and a chaotic policy may flip a few borderline
    landers between failure modes (seen: attitude crash <-> timeout, up to 3 of 100 for the
    paper-faithful DDPG). So the landings must agree within 2 and each failure count within 5.
    """
    from softland.evaluate import run_episodes, summarize_landings
    from softland.policy import load_policy

    table = ROOT / "results" / "table5.json"
    if not table.exists():
        import pytest

        pytest.skip("no committed study results yet")
    rows = json.loads(table.read_text())
    checked = 0
    for key, row in rows.items():
        if row["policy"] is None:
            continue
        policy = load_policy(ROOT / "results" / row["policy"])
        rep = summarize_landings(run_episodes(policy.scenario, lambda env, p=policy: p, row["episodes"], row["eval_seed"]))
        now, then = rep["outcomes"], row["outcomes"]
        assert now.keys() == then.keys(), key
        assert abs(now["landed"] - then["landed"]) <= 2, (key, now, then)
        assert all(abs(now[k] - then[k]) <= 5 for k in now), (key, now, then)
        checked += 1
    assert checked >= 1


def test_controller_trials_take_env_overrides_only(tmp_path):
    import pytest

    from softland.config import ConfigError

    study = {"trials": [{"name": "base-fast", "controller": "baseline", "overrides": ["env.reference.r1=[0.0, 0.0, -100.0]"]}],
             "seeds": [0, 1], "name": "t"}
    path = tmp_path / "study.yaml"
    path.write_text(yaml.safe_dump(study))
    specs = experiments.plan_trials(*experiments.load_study(path))
    assert len(specs) == 1 and specs[0].config is None  # a controller is flown once, not per seed
    assert specs[0].scenario["reference"]["r1"] == [0.0, 0.0, -100.0]
    study["trials"][0]["overrides"] = ["agent.batch_size=3"]
    path.write_text(yaml.safe_dump(study))
    with pytest.raises(ConfigError, match="only env"):
        experiments.plan_trials(*experiments.load_study(path))
