"""A classical controller flown on what its navigation reports (softland.control.navigated)."""

import dataclasses

import numpy as np
import pytest

from softland.config import EXPERIMENTS_DIR, ConfigError
from softland.control.navigated import Navigated, NavigatedState
from softland.control.observer import ObserverController, ObserverGains
from softland.env.outcome import Outcome
from softland.env.vector import VectorLanderEnv
from softland.evaluate import run_episodes
from softland.scenario import DispersionConfig, NavNoiseConfig, load_scenario
from softland.sim.dynamics import MASS, POS, QUAT, RATE, VEL


@pytest.fixture
def navigated():
    return load_scenario(EXPERIMENTS_DIR / "scenarios" / "rcs-navigated.yaml")


def _fly(scenario, periods, seed=3):
    """(reported, filtered, true) states (periods, N, 14) of a flight of the observer on the truth."""
    env = VectorLanderEnv(8, scenario, kernel="python")
    controller, navigation = ObserverController(env), NavigatedState(env)
    obs, info = env.reset(seed=seed)
    out = []
    for _ in range(periods):
        truth = info["truth"]
        out.append((navigation.reported(obs), navigation(obs, truth), truth.state.copy()))
        obs, *_, info = env.step(controller(obs, truth))
    return [np.array(x) for x in zip(*out)]


def test_the_reported_state_is_the_truth_without_navigation_noise(navigated):
    """Nothing dispersed: the state rebuilt from the observation is the truth to float32 rounding, and the
    filtered position stays within a centimetre of it (the filter's prediction is the trapezoid rule)."""
    reported, filtered, true = _fly(navigated, 40)
    for cols, tol in ((POS, 1e-3), (VEL, 1e-4), (QUAT, 1e-6), (RATE, 1e-6), (slice(MASS, MASS + 1), 1e-2)):  # m, m/s, -, rad/s, kg
        np.testing.assert_allclose(reported[..., cols], true[..., cols], atol=tol, rtol=0)
    assert np.abs(filtered[..., POS] - true[..., POS]).max() < 0.01


def test_the_filter_takes_most_of_the_position_noise_out(navigated):
    """Position noise alone (1 m): the filtered position's error is well under the report's."""
    noisy = dataclasses.replace(navigated, dispersions=DispersionConfig(nav_noise=NavNoiseConfig(position_m=1.0)))
    reported, filtered, true = _fly(noisy, 60)
    raw = np.std(reported[20:, :, POS] - true[20:, :, POS])
    kept = np.std(filtered[20:, :, POS] - true[20:, :, POS])
    assert 0.8 < raw < 1.2 and kept < 0.4 * raw, (raw, kept)


def test_the_mass_is_the_nominal_lander_s_when_the_wet_mass_is_drawn(navigated):
    """A drawn wet mass is not observed: the report's mass is the nominal dry mass plus the fuel left."""
    drawn = dataclasses.replace(navigated, dispersions=DispersionConfig(wet_mass_pct=5.0))
    reported, _, true = _fly(drawn, 3)
    fuel_left = true[..., MASS] - (true[0, :, MASS] - navigated.lander.fuel_mass)  # the drawn dry mass
    np.testing.assert_allclose(reported[..., MASS], navigated.lander.dry_mass + fuel_left, rtol=1e-5)
    assert np.abs(reported[..., MASS] - true[..., MASS]).max() > 10.0


@pytest.mark.parametrize("missing", ["position", "mass"])
def test_a_controller_flown_on_its_navigation_needs_the_position_and_the_mass_observed(navigated, missing):
    scenario = dataclasses.replace(navigated, observation=dataclasses.replace(navigated.observation, **{missing: False}))
    env = VectorLanderEnv(2, scenario)
    with pytest.raises(ConfigError, match=rf"observation.{missing}: a controller flown on its navigation rebuilds the state"):
        Navigated(env, ObserverController(env))


def test_a_controller_flown_on_its_navigation_refuses_a_planned_reference():
    """The precision task's dv_b is about each lander's plan, which the rebuilt state does not know."""
    env = VectorLanderEnv(2, load_scenario(EXPERIMENTS_DIR / "scenarios" / "precision.yaml"))
    with pytest.raises(ConfigError, match=r"reference.mode: .* not a plan: got 'optimal'"):
        NavigatedState(env)


def test_a_study_trial_of_a_controller_its_scenario_cannot_fly_is_refused_when_planned(tmp_path):
    """A study names observer-navigated on the paper's lander (no position observed): planning the trials refuses it."""
    from softland.study.config import load_study, plan_trials

    study = tmp_path / "study.yaml"
    study.write_text("name: s\nseeds: [0]\ntrials:\n  - {name: nav, controller: observer-navigated}\n")
    cfg, base = load_study(study)
    with pytest.raises(ConfigError, match=r"trials.nav.controller: observation.position: "):
        plan_trials(cfg, base)


def test_the_acceleration_observer_lands_the_landers_whose_mass_the_navigation_gets_wrong(navigated):
    """Flown on its navigation, the observer believes the nominal mass; under a 10% wet-mass dispersion and one
    period of delay it lands every validation lander with the acceleration observer, and fewer without it."""
    drawn = dataclasses.replace(navigated, dispersions=DispersionConfig(wet_mass_pct=10.0, delay_steps=1))
    landed = {}
    for name, gains in (("with", None), ("without", ObserverGains(acceleration_observer_time_s=1e9))):
        res = run_episodes(drawn, lambda env, g=gains: Navigated(env, ObserverController(env, g)), 40, 31337)
        landed[name] = int((res["outcome"] == Outcome.LANDED).sum())
    assert landed["with"] == 40 and landed["without"] <= 36, landed


def test_the_evaluate_command_refuses_a_scenario_the_controller_cannot_fly_in_one_line(capsys):
    from softland.evaluate import main

    assert main(["--controller", "observer-navigated", "--episodes", "3"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: observation.position:"), err
