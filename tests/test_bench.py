"""softland.bench train --config: one run's rates and its time to a validation target (the figures
themselves live in docs/benchmarks.md, never in tests)."""

import json

import yaml

from softland import bench
from softland.bench_agents import bench_config

TINY = {"algo": "sac", "agent": {"hidden": [16], "batch_size": 16},
        "train": {"total_steps": 400, "warmup_steps": 200, "eval_every": 200, "eval_episodes": 2, "checkpoint_every": 0}}


def test_bench_train_of_a_config_reports_its_rates_and_when_it_reached_the_target(tmp_path, capsys):
    config = tmp_path / "tiny.yaml"
    config.write_text(yaml.safe_dump(TINY))
    out = tmp_path / "bench.json"
    assert bench.main(["train", "--config", str(config), "--episodes", "3", "--json", str(out)]) == 0
    result = json.loads(out.read_text())
    assert result["env_steps"] == 400 and result["updates"] == 201  # one update per env step from the end of the warm-up on
    assert result["env_steps_per_s"] > 0 and result["updates_per_s"] > 0
    assert [c["env_steps"] for c in result["curve"]] == [200, 400]
    assert "validation landers" in capsys.readouterr().out
    reached = bench_config(config, tmp_path / "again", episodes=3, target=0.0)["time_to_target"]  # any policy lands 0%
    assert reached["env_steps"] == 200 and reached["wall_s"] > 0


def test_bench_train_refuses_a_config_without_evaluations(tmp_path, capsys):
    config = tmp_path / "tiny.yaml"
    config.write_text(yaml.safe_dump({**TINY, "train": {**TINY["train"], "eval_every": 0}}))
    assert bench.main(["train", "--config", str(config)]) == 2
    assert "eval_every is 0" in capsys.readouterr().err


def test_bench_update_times_a_chosen_batch_on_chosen_threads_and_refuses_a_bad_one(tmp_path, capsys):
    import pytest
    import torch

    from softland.bench_agents import bench_update

    threads = torch.get_num_threads()
    try:
        torch.set_num_threads(1)
        (row,) = bench_update(["ddpg"], count=8, repeats=1, batch=64)
    finally:
        torch.set_num_threads(threads)
    assert row["batch"] == 64 and row["threads"] == 1 and row["us_per_sample"] == pytest.approx(1e6 / (64 * row["updates_per_s"]))
    with pytest.raises(SystemExit):
        bench.main(["update", "--batch", "0"])
    assert "--batch must be in [1, 65536]" in capsys.readouterr().err
