"""Scenario config: typed loading, clear errors naming the key."""

from pathlib import Path

import pytest

from softland.config import ConfigError, apply_overrides, from_dict, read_yaml, to_dict
from softland.scenario import SCENARIO_DIR, ScenarioConfig, load_scenario

ROOT = Path(__file__).resolve().parents[1]


def test_paper_yaml_matches_the_documented_defaults():
    assert load_scenario(SCENARIO_DIR / "paper.yaml") == ScenarioConfig()


def test_round_trip():
    cfg = load_scenario()
    assert from_dict(ScenarioConfig, to_dict(cfg)) == cfg


def test_velocity_tracking_scenario_loads():
    cfg = load_scenario(SCENARIO_DIR / "velocity_tracking.yaml")
    assert cfg.reference.mode == "constant"
    assert cfg.initial.dv_body_low == (-2.0, 2.0, 10.0)


@pytest.mark.parametrize(
    "data, key",
    [
        ({"lander": {"t_mni": 1.0}}, "lander.t_mni"),
        ({"landr": {}}, "landr"),
        ({"lander": {"t_min": "lots"}}, "lander.t_min"),
        ({"lander": {"t_min": 3000.0}}, "lander.t_min"),
        ({"lander": {"wet_mass": 0.0}}, "lander.wet_mass"),
        ({"lander": {"wet_mass": -5.0}}, "lander.wet_mass"),
        ({"lander": {"isp": 0}}, "lander.isp"),
        ({"lander": {"size": [3.0, 3.0]}}, "lander.size"),
        ({"lander": {"fuel_mass": 1700.0}}, "lander.fuel_mass"),
        ({"sim": {"dt": 0.0}}, "sim.dt"),
        ({"sim": {"substeps": 0}}, "sim.substeps"),
        ({"sim": {"substeps": 1.5}}, "sim.substeps"),
        ({"wind": {"enabled": "yes"}}, "wind.enabled"),
        ({"reference": {"mode": "spiral"}}, "reference.mode"),
        ({"sim": {"timeout": "never"}}, "sim.timeout"),
        ({"observation": {"position_scale": 0.0}}, "observation.position_scale"),
        ({"observation": {"altitude": True}}, "observation.altitude"),
        ({"initial": {"position_low": [0, 0, 400], "position_high": [1, 1, 300]}}, "initial.position_low"),
        ({"initial": {"dv_body_low": [5, 0, 0], "dv_body_high": [-5, 0, 0]}}, "initial.dv_body_low"),
        ({"wind": {"gust_period": [10.0, 2.0]}}, "wind.gust_period"),
        ({"reward": {"crash": 100.0}}, "reward.crash"),
        ({"lander": {"t_min": float("nan")}}, "lander.t_min"),
        ({"lander": 5}, "lander"),
    ],
)
def test_bad_config_names_the_key(data, key):
    with pytest.raises(ConfigError) as err:
        from_dict(ScenarioConfig, data)
    assert err.value.key == key
    assert str(err.value).startswith(key + ":")


def test_malformed_yaml_names_the_file(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("lander: {t_min: [1, 2\n")
    with pytest.raises(ConfigError, match="malformed YAML in .*bad.yaml"):
        read_yaml(bad)


def test_missing_file_and_non_mapping(tmp_path):
    with pytest.raises(ConfigError, match="cannot read config file"):
        read_yaml(tmp_path / "nope.yaml")
    lst = tmp_path / "list.yaml"
    lst.write_text("- 1\n- 2\n")
    with pytest.raises(ConfigError, match="mapping at the top level"):
        read_yaml(lst)


def test_overrides_are_typed_and_checked():
    data = apply_overrides({}, ["lander.t_min=1000", "wind.enabled=false", "initial.yaw_deg=0"])
    cfg = from_dict(ScenarioConfig, data)
    assert cfg.lander.t_min == 1000.0 and cfg.wind.enabled is False and cfg.initial.yaw_deg == 0.0
    # YAML 1.1 reads 1e3 (no dot) as a string; a float field still takes it, a word is still refused
    assert from_dict(ScenarioConfig, apply_overrides({}, ["lander.t_min=1e3"])).lander.t_min == 1000.0
    with pytest.raises(ConfigError, match="lander.t_min: expected a number, got 'lots'"):
        from_dict(ScenarioConfig, apply_overrides({}, ["lander.t_min=lots"]))
    with pytest.raises(ConfigError, match="lander.t_mni"):
        from_dict(ScenarioConfig, apply_overrides({}, ["lander.t_mni=3"]))
    with pytest.raises(ConfigError, match="key=value"):
        apply_overrides({}, ["lander.t_min"])
    with pytest.raises(ConfigError, match="is not a section"):
        apply_overrides({"lander": {"t_min": 1.0}}, ["lander.t_min.x=3"])


def test_shipped_configs_are_found_by_name_from_any_directory_and_a_mistyped_path_is_not(tmp_path, monkeypatch, capsys):
    from softland.config import find_config
    from softland.runconfig import load_run_config
    from softland.scenario import load_dispersions, load_scenario

    monkeypatch.chdir(tmp_path)  # outside the clone
    cfg = load_run_config("sac-precision")
    assert cfg.env.reference.mode == "optimal" and load_run_config("sac-precision.yaml") == cfg
    assert load_dispersions("nominal") == load_dispersions(ROOT / "experiments" / "dispersions" / "nominal.yaml")
    assert load_scenario("precision") == load_scenario("scenarios/precision") == cfg.env
    (tmp_path / "mine.yaml").write_text("algo: sac\nenv: scenarios/precision\n")  # a user's config naming a shipped scenario
    assert load_run_config("mine.yaml").env == cfg.env
    with pytest.raises(ConfigError, match="no scenario 'my/dir/paper.yaml'.*precision"):
        find_config("my/dir/paper.yaml", "scenario")
    for missing in ("./sac-precision.yaml", "./nominal"):  # a path to the working directory, never the shipped file of its name
        with pytest.raises(ConfigError, match=f"no campaign '{missing}'"):
            find_config(missing, "campaign")
    from softland import train

    assert train.main(["--config", "./sac-precision", "--no-progress"]) == 2  # the CLI keeps the ./ (argparse's Path() would drop it)
    assert "no run config './sac-precision'" in capsys.readouterr().err and not (tmp_path / "runs").exists()
    monkeypatch.setenv("HOME", str(tmp_path))
    assert find_config("~/mine.yaml", "run config") == tmp_path / "mine.yaml"  # ~ is the user's home, not a folder named ~


def test_a_shipped_study_and_sweep_by_name_write_under_the_working_directory_never_the_package(tmp_path, monkeypatch, capsys):
    from softland.config import EXPERIMENTS_DIR
    from softland.study.config import load_study, plan_trials
    from softland.sweep import load_sweep

    in_clone, base = load_study(EXPERIMENTS_DIR / "paper.yaml")  # a path: beside the file, as before
    assert Path(in_clone.runs_dir) == (EXPERIMENTS_DIR.parent / "runs" / "paper").resolve()
    monkeypatch.chdir(tmp_path)  # outside the clone
    study, named_base = load_study("paper")
    assert (Path(study.runs_dir), Path(study.results_dir)) == (tmp_path / "runs" / "paper", tmp_path / "results")
    assert named_base == base and study.trials == in_clone.trials  # its trial configs are the shipped ones
    spec = next(s for s in plan_trials(study, named_base) if s.name == "sac-precision")
    assert spec.run_dir == str(tmp_path / "runs" / "paper" / "sac-precision-seed0") and spec.config["env"]["reference"]["mode"] == "optimal"
    quick, _ = load_study("paper.yaml", quick=True)
    assert Path(quick.results_dir) == tmp_path / "runs" / "paper-quick" / "results"
    sweep, run_config = load_sweep("sac-precision")
    assert sweep.name == "sac-precision" and run_config["algo"] == "sac"
    from softland import experiments

    assert experiments.main(["no-such-study", "--report-only"]) == 2
    assert "no study 'no-such-study'" in capsys.readouterr().err and "paper" in experiments._parser().format_help()
    assert not any(tmp_path.iterdir())  # nothing written by loading
