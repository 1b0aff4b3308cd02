"""Dispersions (issue 20): each key against a hand computation, draws reproducible and
independent of the batch size, noise in the observation only, failed thrusters."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from softland.checkpoint import decode, encode
from softland.config import ConfigError, from_dict
from softland.env.vector import VectorLanderEnv
from softland.evaluate import main as evaluate_main
from softland.scenario import DispersionConfig, EngineOutConfig, NavNoiseConfig, load_dispersions
from softland.sim.thrusters import thruster_directions, thruster_positions

NOMINAL = "experiments/dispersions/nominal.yaml"


def _env(paper, n=4, seed=7, **keys):
    env = VectorLanderEnv(n, dataclasses.replace(paper, dispersions=DispersionConfig(**keys)), kernel="python")
    env.reset(seed=seed)
    return env


def _draws(seed, i, steps=250, thrust_noise=False):
    """Lander i's documented stream: 29 uniforms, then the thrust noise (T, 6)."""
    child = np.random.SeedSequence(seed).spawn(i + 1)[i]
    rng = np.random.default_rng(np.random.SeedSequence(child.entropy, spawn_key=(*child.spawn_key, 1)))
    u = rng.random(29)
    return u, (rng.standard_normal((steps, 6), dtype=np.float32) if thrust_noise else None)


def test_the_nominal_campaign_loads_and_bad_keys_are_named():
    d = load_dispersions(NOMINAL)
    assert d.active and d.wet_mass_pct == 5.0 and d.nav_noise.position_m == 1.0 and d.engine_out.probability == 0.0
    assert not DispersionConfig().active
    with pytest.raises(ConfigError, match="ips_pct: unknown key"):
        from_dict(DispersionConfig, {"ips_pct": 3.0})
    with pytest.raises(ConfigError, match=r"engine_out.probability: must be in \[0, 1\]"):
        from_dict(DispersionConfig, {"engine_out": {"probability": 1.5}})
    with pytest.raises(ConfigError, match="engine_out.mode: must be one of"):
        from_dict(DispersionConfig, {"engine_out": {"mode": "exploded"}})
    with pytest.raises(ConfigError, match="nav_noise.rate_dps: a standard deviation"):
        from_dict(DispersionConfig, {"nav_noise": {"rate_dps": -1.0}})


def test_evaluate_refuses_a_bad_campaign_in_one_line_before_flying(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("delay_steps: -1\n")
    assert evaluate_main(["--controller", "baseline", "--episodes", "5", "--dispersions", str(bad)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["error: delay_steps: must be in [0, 50] control periods, got -1"]


def test_draws_are_reproducible_and_independent_of_the_batch_size(paper):
    cfg = dict(wet_mass_pct=5.0, thrust_bias_pct=3.0, misalignment_deg=0.5, thrust_noise_pct=1.0, nav_noise=NavNoiseConfig(position_m=1.0))
    small, big, again = _env(paper, 3, **cfg), _env(paper, 8, **cfg), _env(paper, 3, **cfg)
    for a, b, c in zip(small.dispersed, big.dispersed, again.dispersed):
        for x, y, z in zip(*(v if isinstance(v, tuple) else (v,) for v in (a, b, c))):
            if isinstance(x, np.ndarray):  # docs/reproducibility.md: exact for the same batch, to rounding across batches
                np.testing.assert_allclose(x, y[:3], rtol=1e-12, atol=1e-12)
                np.testing.assert_array_equal(x, z)
    np.testing.assert_allclose(small.state, big.state[:3], rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(small.state, again.state)
    # the nominal draws (initial state, wind) do not move when dispersions are switched on
    nominal = VectorLanderEnv(3, paper, kernel="python")
    nominal.reset(seed=7)
    np.testing.assert_array_equal(small.state[:, :13], nominal.state[:, :13])
    for a, b in zip(small.lander.wind, nominal.lander.wind):
        np.testing.assert_array_equal(a, b)


def test_each_key_changes_the_lander_as_documented(paper):
    lander, seed = paper.lander, 7
    env = _env(paper, 3, seed, wet_mass_pct=5.0, isp_pct=3.0, thrust_bias_pct=3.0, misalignment_deg=0.5, com_offset_m=0.05, inertia_pct=10.0,
               wind_scale=2.0)
    d = env.dispersed
    nominal = VectorLanderEnv(3, paper, kernel="python")
    nominal.reset(seed=seed)
    for i in range(3):
        u, _ = _draws(seed, i)
        m0 = lander.wet_mass * (1 + 0.05 * (2 * u[0] - 1))
        assert env.state[i, 13] == pytest.approx(m0) and d.params.dry_mass[i] == pytest.approx(m0 - lander.fuel_mass)
        assert d.params.exhaust_velocity[i] == pytest.approx(lander.isp * lander.g0 * (1 + 0.03 * (2 * u[1] - 1)))
        np.testing.assert_allclose(d.gain[i], 1 + 0.03 * (2 * u[2:8] - 1))
        directions = d.params.force_matrix[i].T  # (6, 3)
        np.testing.assert_allclose(np.linalg.norm(directions, axis=1), 1.0)
        tilt = np.degrees(np.arccos(np.clip(np.sum(directions * thruster_directions(lander), axis=1), -1, 1)))
        np.testing.assert_allclose(tilt, 0.5 * u[8:14], atol=1e-5)
        com = 0.05 * (2 * u[20:23] - 1)
        np.testing.assert_allclose(d.params.torque_matrix[i].T, np.cross(thruster_positions(lander) - com, directions), atol=1e-12)
        np.testing.assert_allclose(d.params.inertia_per_mass[i], env.params.inertia_per_mass * (1 + 0.1 * (2 * u[23:26] - 1)))
    np.testing.assert_allclose(env.lander.wind.steady, 2.0 * nominal.lander.wind.steady)
    np.testing.assert_allclose(env.lander.wind.amplitude, 2.0 * nominal.lander.wind.amplitude)
    # a step: thrust = gain x command, and the mass falls by sum(T) dt / (I_sp g0) of each lander
    m_before = env.state[:, 13].copy()
    _, _, _, _, info = env.step(np.zeros((3, 6)))
    np.testing.assert_allclose(info["thrust"], 1980.0 * d.gain)
    np.testing.assert_allclose(m_before - env.state[:, 13], info["thrust"].sum(1) * 0.2 / d.params.exhaust_velocity, rtol=1e-12)


def test_com_offset_torque_is_minus_offset_cross_thrust(paper):
    """Six equal thrusts give no torque about the nominal centre of mass; about an offset one, -c x F."""
    env = _env(paper, 2, com_offset_m=0.05)
    d = env.dispersed
    thrust = np.full(6, 2000.0)
    for i in range(2):
        com = 0.05 * (2 * _draws(7, i)[0][20:23] - 1)
        force = d.params.force_matrix[i] @ thrust
        np.testing.assert_allclose(d.params.torque_matrix[i] @ thrust, -np.cross(com, force), atol=1e-9)


def test_thrust_noise_multiplies_each_command(paper):
    env = _env(paper, 2, thrust_noise_pct=1.0)
    for k in range(3):
        _, _, _, _, info = env.step(np.zeros((2, 6)))
        for i in range(2):
            noise = _draws(7, i, thrust_noise=True)[1]
            np.testing.assert_allclose(info["thrust"][i], 1980.0 * (1 + 0.01 * noise[k].astype(np.float64)), rtol=1e-12)


def test_navigation_noise_reaches_the_observation_only(paper):
    noisy = _env(paper, 5, nav_noise=NavNoiseConfig(position_m=1.0, velocity_mps=0.1, attitude_deg=0.5, rate_dps=0.2))
    clean = VectorLanderEnv(5, paper, kernel="python")
    obs_clean, _ = clean.reset(seed=7)
    obs_noisy = noisy.observe()
    assert np.abs(obs_noisy - obs_clean).max() > 1e-3  # velocity, attitude and rates are observed
    rng = np.random.default_rng(0)
    for _ in range(20):
        a = rng.uniform(-0.3, 0.3, (5, 6))
        o1, r1, t1, _, i1 = clean.step(a)
        o2, r2, t2, _, i2 = noisy.step(a)
        # the same flight to rounding (a dispersed env applies its per-lander matrices with einsum)
        np.testing.assert_allclose(noisy.state, clean.state, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(r1, r2, rtol=1e-12)
        np.testing.assert_array_equal(i1["outcome"], i2["outcome"])
        assert np.abs(o1 - o2)[:, 0:3].max() > 1e-3 and np.abs(o1 - o2)[:, 9:12].max() > 1e-4
        # the noise has the configured size: the body-frame velocity error differs by ~0.1 m/s
        assert 0.01 < np.std(o1[:, 0:3] - o2[:, 0:3]) < 0.5


@pytest.mark.parametrize("mode", ["off", "stuck"])
def test_a_failed_thruster_gives_no_thrust_or_holds_its_command(paper, mode):
    env = _env(paper, 6, engine_out=EngineOutConfig(probability=1.0, time=(0.4, 0.4), mode=mode))
    d = env.dispersed
    assert (d.failed >= 0).all() and np.allclose(d.fail_time, 0.4)
    rows, failed = np.arange(6), d.failed.copy()
    held = None
    for k in range(5):  # (a thruster off tumbles the lander within about a second: then it resets)
        command = np.full((6, 6), -1.0 + 0.3 * k)  # the commands change every period
        _, _, terminated, truncated, info = env.step(command)
        assert not (terminated | truncated).any()
        given = info["thrust"][rows, failed]
        if k < 2:  # the periods starting at 0 s and 0.2 s, before the failure
            np.testing.assert_allclose(given, 1080.0 + 900.0 * 0.3 * k)
        elif mode == "off":
            assert (given == 0.0).all()
        else:
            held = given if held is None else held
            np.testing.assert_array_equal(given, held)
            np.testing.assert_allclose(held, 1080.0 + 900.0 * 0.3 * 2)
        working = np.ones((6, 6), dtype=bool)
        working[rows, failed] = False
        np.testing.assert_allclose(info["thrust"][working], 1080.0 + 900.0 * 0.3 * k)


def test_engine_out_probability_and_times():
    from softland.scenario import load_scenario

    env = _env(load_scenario(), 400, engine_out=EngineOutConfig(probability=0.5, time=(5.0, 20.0)))
    d = env.dispersed
    assert 160 < (d.failed >= 0).sum() < 240
    assert set(d.failed[d.failed >= 0].tolist()) == set(range(6))
    assert (d.fail_time >= 5.0).all() and (d.fail_time <= 20.0).all()


def test_commands_take_effect_delay_steps_late(paper):
    env = _env(paper, 2, delay_steps=2)
    given = []
    for k in range(5):
        _, _, _, _, info = env.step(np.full((2, 6), -1.0 + 0.4 * k))
        given.append(info["thrust"][0, 0])
    np.testing.assert_allclose(given, [1980.0, 1980.0, 1080.0, 1080.0 + 360.0, 1080.0 + 720.0])


def test_each_lander_draws_its_delay_and_gets_the_command_of_that_many_periods_ago(paper):
    env = _env(paper, 48, delay_steps=[0, 2])
    delay = env.dispersed.delay.copy()  # the reset layer writes new episodes in place
    assert set(delay.tolist()) == {0, 1, 2}
    actions = np.random.default_rng(0).uniform(-1, 1, (6, 48, 6))
    lander, flying = env.scenario.lander, np.ones(48, dtype=bool)
    for k in range(6):
        _, _, terminated, truncated, info = env.step(actions[k])
        sent = np.stack([actions[k - d, i] if k >= d else np.zeros(6) for i, d in enumerate(delay)])  # the queue starts at a = 0
        thrust = lander.t_min + (sent + 1.0) / 2.0 * (lander.t_max - lander.t_min)
        np.testing.assert_allclose(info["thrust"][flying], thrust[flying])
        flying &= ~(terminated | truncated)  # a new episode draws its delay anew
    assert flying.sum() > 40
    again = _env(paper, 48, delay_steps=[0, 2])
    np.testing.assert_array_equal(again.dispersed.delay, delay)


def test_a_drawn_delay_leaves_the_other_draws_as_they_were(paper):
    cfg = dict(load_dispersions(NOMINAL).__dict__)
    fixed, drawn = _env(paper, 5, **{**cfg, "delay_steps": 2}), _env(paper, 5, **{**cfg, "delay_steps": [0, 2]})
    assert fixed.dispersed.delay is None
    for a, b in zip(fixed.dispersed[:-1], drawn.dispersed[:-1]):
        for x, y in zip(*(v if isinstance(v, tuple) else (v,) for v in (a, b))):
            np.testing.assert_array_equal(x, y)
    assert DispersionConfig(delay_steps=[1, 1]) == DispersionConfig(delay_steps=1)
    with pytest.raises(ConfigError, match=r"delay_steps: a range is \[lowest, highest\], got \[2, 1\]"):
        from_dict(DispersionConfig, {"delay_steps": [2, 1]})
    with pytest.raises(ConfigError, match=r"delay_steps: must be in \[0, 50\]"):
        from_dict(DispersionConfig, {"delay_steps": [0, 51]})


def test_a_drawn_delay_is_refused_where_one_delay_is_flown(paper):
    from softland.control.observer import ObserverController
    from softland.robustness import columns

    with pytest.raises(ConfigError, match=r"delay_steps: a robustness campaign flies one delay"):
        columns(DispersionConfig(delay_steps=[0, 2]))
    with pytest.raises(ConfigError, match=r"dispersions.delay_steps: the observer pairs its rates with one known delay"):
        ObserverController(_env(paper, 2, delay_steps=[0, 2]))


@pytest.mark.parametrize("delay", [1, [0, 2]])
def test_a_dispersed_env_resumes_exactly_through_a_checkpoint(paper, delay):
    cfg = dict(load_dispersions(NOMINAL).__dict__)
    cfg["engine_out"] = EngineOutConfig(probability=0.5, time=(0.0, 5.0), mode="stuck")
    cfg["delay_steps"] = delay
    a = _env(paper, 4, **cfg)
    rng = np.random.default_rng(3)
    actions = rng.uniform(-1, 1, (60, 4, 6))
    for k in range(20):
        a.step(actions[k])
    b = VectorLanderEnv(4, a.scenario, kernel="python")
    b.load_state_dict(decode(encode(a.state_dict())))
    for k in range(20, 60):
        oa, ra, *_ = a.step(actions[k])
        ob, rb, *_ = b.step(actions[k])
        np.testing.assert_array_equal(oa, ob)
        np.testing.assert_array_equal(ra, rb)


def test_a_run_config_names_its_campaign_by_file(tmp_path):
    from softland.config import apply_overrides, read_yaml
    from softland.runconfig import from_mapping, resolve

    data = resolve(read_yaml("experiments/sac-tuned.yaml"), Path("experiments"))
    cfg = from_mapping(apply_overrides(data, ["env.dispersions=dispersions/nominal.yaml"]))
    assert cfg.env.dispersions == load_dispersions(NOMINAL)
    scenario = tmp_path / "scenario.yaml"
    (tmp_path / "mine.yaml").write_text("isp_pct: 2.0\n")
    scenario.write_text("dispersions: mine.yaml\n")
    run = tmp_path / "run.yaml"
    run.write_text("algo: sac\nenv: scenario.yaml\n")
    cfg = from_mapping(resolve(read_yaml(run), tmp_path))
    assert cfg.env.dispersions == DispersionConfig(isp_pct=2.0)
    with pytest.raises(ConfigError, match="env.dispersions: no campaign .dispersions/none.yaml."):
        from_mapping(apply_overrides(data, ["env.dispersions=dispersions/none.yaml"]))


def test_the_harsh_campaign_is_every_nominal_key_raised_and_the_table_flies_it_and_the_delays():
    from softland.config import to_dict
    from softland.robustness import HARSH, columns

    nominal, harsh = (to_dict(load_dispersions(name)) for name in ("nominal", HARSH))
    flat = {}
    for key, value in nominal.items():
        for k, v in (value.items() if isinstance(value, dict) else [(None, value)]):
            if isinstance(v, float) and v > 0 and key != "engine_out":
                got = harsh[key][k] if k else harsh[key]
                flat[f"{key}.{k}" if k else key] = got / v
    assert len(flat) == 12 and all(1.4 <= r <= 2.0 for r in flat.values()), flat  # every active key, wind included
    cols = columns(load_dispersions("nominal"))
    assert cols["together_delay_1"] == dataclasses.replace(cols["together"], delay_steps=1)
    assert cols["together_delay_2"].delay_steps == 2
    assert cols["harsh"] == load_dispersions(HARSH)
    assert "harsh" not in columns(load_dispersions(HARSH))  # a harsh campaign's own table has it as "together"
