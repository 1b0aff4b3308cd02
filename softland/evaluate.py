"""Batched Monte Carlo evaluation of a controller or trained policy.

    python -m softland.evaluate --controller baseline --episodes 1000 --seed 0 [--scenario FILE] [--json OUT]
    python -m softland.evaluate --policy RUN_DIR_OR_FILE --episodes 100 --seed 100000

All episodes run as one batch, lander i seeded by SeedSequence(seed).spawn(episodes)[i];
each lander flies exactly one episode.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np

from softland.checkpoint import KeyedRecords, check_output_path, write_json
from softland.config import shipped_names, to_dict
from softland.control.privileged import act
from softland.env.outcome import OUTCOME_NAMES, Outcome
from softland.env.truth import Truth
from softland.env.vector import VectorLanderEnv
from softland.env.wrappers import EpisodeStatistics, GymnasiumVectorEnv
from softland.runconfig import MAX_SEED
from softland.scenario import ScenarioConfig, load_dispersions, load_scenario, main_engine_inputs
from softland.sim.dynamics import MASS, POS, VEL
from softland.stats import summarize, wilson_interval
from softland.version import __version__

Policy = Callable[[np.ndarray], np.ndarray]
# what each lander's episode ends with
_EPISODE_KEYS = ("episode_return", "episode_length", "landing_error", "touchdown_speed", "fuel_used", "flight_time")


def run_episodes(
    scenario: ScenarioConfig,
    make_policy: Callable[[VectorLanderEnv], Policy],
    episodes: int,
    seed: int,
    record: bool = False,
    plan_memo: dict | None = None,
    kernel: str | None = None,
) -> dict:
    """Fly ``episodes`` landers once each; return per-episode arrays (and trajectories if ``record``).

    A privileged controller (:class:`~softland.control.privileged.Privileged`) is handed each step's
    truth; any other policy sees the observation alone. A policy with a ``retire(mask)`` method is
    told which landers' episodes are recorded, so it can stop spending effort (an optimiser's
    solves) on the episodes that follow them.
    ``plan_memo``: a dict that keeps the precision task's plans for the next evaluation of the same landers.
    ``kernel``: the env's (:class:`VectorLanderEnv`; default ``scenario.sim.kernel``); the step compiled and
    interpreted agree to rounding. ``kernel`` of the result names the one that ran.
    """
    lander = VectorLanderEnv(episodes, scenario, plan_memo=plan_memo, kernel=kernel)
    policy = make_policy(lander)
    env = EpisodeStatistics(lander)
    obs, info = env.reset(seed=seed)
    lander.retire(np.ones(episodes, dtype=bool))  # one episode each: the autoresets after it solve no plan
    truth = info["truth"]
    out = _unfinished_results(truth, lander.kernel)
    d = truth.dispersed
    watch = d is not None and bool((d.failed >= 0).any())
    finished = np.zeros(episodes, dtype=bool)
    traj_pos, traj_dv = [truth.state[:, POS].copy()], [obs[:, 0:3].copy()]
    while not finished.all():
        if watch:
            now = truth.thruster_out & ~finished & np.isnan(out["failure_state"][:, 0])
            out["failure_state"][now] = truth.state[now]
        obs, _, terminated, truncated, info = env.step(act(policy, obs, truth))
        truth = info["truth"]
        done = (terminated | truncated) & ~finished
        if record:
            pos, dv = _trajectory_step(truth, obs, info, finished, done)
            traj_pos.append(pos)
            traj_dv.append(dv)
        if done.any():
            for k in (*_EPISODE_KEYS, "outcome", "final_position", "final_state"):
                out[k][done] = info[k][done]
            finished |= done
            if hasattr(policy, "retire"):
                policy.retire(finished)
    if record:
        out["trajectory_position"] = np.stack(traj_pos, axis=1)  # (n, T, 3), NaN after the end
        out["trajectory_dv_body"] = np.stack(traj_dv, axis=1)
    return out


def _unfinished_results(truth: Truth, kernel: str) -> dict:
    """:func:`run_episodes`'s result before any lander's episode ends: NaN, and the start each flies from."""
    n, dim = truth.state.shape
    out = {k: np.full(n, np.nan) for k in _EPISODE_KEYS}
    out["outcome"] = np.zeros(n, dtype=np.int8)
    out["kernel"] = kernel
    out["final_position"] = np.full((n, 3), np.nan)
    out["final_state"] = np.full((n, dim), np.nan)  # the true state at the end
    out["initial_state"] = truth.state.copy()
    d = truth.dispersed
    if d is not None:  # which thruster fails and when (-1: none), for engine-out studies
        out["failed_thruster"], out["fail_time"] = d.failed.copy(), np.where(d.failed >= 0, d.fail_time, np.nan)
        out["failure_state"] = np.full((n, dim), np.nan)  # the true state as the thruster goes out
    return out


def _trajectory_step(truth: Truth, obs: np.ndarray, info: dict, finished: np.ndarray, done: np.ndarray):
    """One step of the recorded trajectories: (positions, body-frame velocity errors), NaN once a
    lander's episode is over; an episode ending now keeps its final observation's error."""
    alive = ~finished
    pos = np.where(alive[:, None], truth.state[:, POS], np.nan)
    dv = np.where(alive[:, None], obs[:, 0:3], np.nan)
    if done.any():
        pos[done] = np.nan
        dv[done] = info["final_obs"][done, 0:3]
    return pos, dv


def summarize_landings(results: dict) -> dict:
    """Success rate with Wilson interval, counts per outcome, metric medians and p95."""
    outcome = results["outcome"]
    n = int(outcome.size)
    landed = outcome == Outcome.LANDED
    touched = landed | (outcome == Outcome.HARD_LANDING)
    k = int(landed.sum())
    lo, hi = wilson_interval(k, n)
    rep = {
        "episodes": n,
        "success_rate": k / n,
        "success_ci95": [lo, hi],
        "outcomes": {name: int((outcome == o).sum()) for o, name in OUTCOME_NAMES.items()},
        "landing_error_m": summarize(results["landing_error"][touched]),
        "touchdown_speed_mps": summarize(results["touchdown_speed"][touched]),
        "fuel_used_kg": summarize(results["fuel_used"]),
        "flight_time_s": summarize(results["flight_time"]),
        "episode_return": summarize(results["episode_return"]),
    }
    if "kernel" in results:
        rep["kernel"] = results["kernel"]  # the step kernel that flew these landings (docs/reproducibility.md)
    if "fuel_bound" in results:  # propellant against each lander's convex optimum, over soft landings
        rep["fuel_bound_kg"] = summarize(results["fuel_bound"])
        rep["fuel_ratio"] = summarize((results["fuel_used"] / results["fuel_bound"])[landed])
    return rep


def per_episode(results: dict) -> list[dict]:
    """Each lander's start and end, for ``--json``: what a reader needs to redo any statistic."""
    rows = []
    for i in range(results["outcome"].size):
        s = results["initial_state"][i]
        row = {"initial_position": s[POS].tolist(), "initial_velocity": s[VEL].tolist(), "initial_mass": float(s[MASS]),
               "outcome": OUTCOME_NAMES.get(int(results["outcome"][i]), "running"),
               "fuel_used_kg": float(results["fuel_used"][i]), "landing_error_m": float(results["landing_error"][i]),
               "touchdown_speed_mps": float(results["touchdown_speed"][i]), "flight_time_s": float(results["flight_time"][i])}
        if "fuel_bound" in results:
            row["fuel_bound_kg"] = float(results["fuel_bound"][i])
        rows.append(row)
    return rows


def format_report(rep: dict, title: str = "") -> str:
    lo, hi = rep["success_ci95"]
    lines = []
    if title:
        lines.append(title)
    lines.append(
        f"success rate: {rep['success_rate']:.1%} ({int(round(rep['success_rate'] * rep['episodes']))}"
        f"/{rep['episodes']}), 95% Wilson CI [{lo:.1%}, {hi:.1%}]"
    )
    lines.append("outcomes: " + ", ".join(f"{k} {v}" for k, v in rep["outcomes"].items()))
    for key, label in (
        ("landing_error_m", "landing error (m, touchdowns)"),
        ("touchdown_speed_mps", "touchdown speed (m/s, touchdowns)"),
        ("fuel_used_kg", "fuel used (kg)"),
        ("flight_time_s", "flight time (s)"),
        ("episode_return", "episode return"),
        ("fuel_bound_kg", "convex fuel bound (kg)"),
        ("fuel_ratio", "fuel / bound (landed)"),
    ):
        if key not in rep:
            continue
        s = rep[key]
        if s["n"]:
            lines.append(f"{label}: median {s['median']:.3g}, p95 {s['p95']:.3g} (n={s['n']})")
        else:
            lines.append(f"{label}: none")
    return "\n".join(lines)


def baseline_policy(env: VectorLanderEnv) -> Policy:
    from softland.control.baseline import BaselineController

    return BaselineController(env)


def lcvx_policy(env: VectorLanderEnv) -> Policy:
    from softland.control.lcvx import LcvxController

    return LcvxController(env)


def observer_policy(env: VectorLanderEnv) -> Policy:
    from softland.control.observer import ObserverController

    return ObserverController(env)


def navigated_observer_policy(env: VectorLanderEnv) -> Policy:
    """The observer flown on the state its navigation reports (needs ``observation.position`` and ``mass``)."""
    from softland.control.navigated import Navigated
    from softland.control.observer import ObserverController

    return Navigated(env, ObserverController(env))


CONTROLLERS = {"baseline": baseline_policy, "lcvx": lcvx_policy, "observer": observer_policy, "observer-navigated": navigated_observer_policy}


def check_controller(name: str, scenario: ScenarioConfig) -> None:
    """Build controller ``name`` for one lander of ``scenario``: a scenario it cannot fly raises its
    :class:`~softland.config.ConfigError` here, before any flight."""
    CONTROLLERS[name](VectorLanderEnv(1, scenario))


def controller_gains(name: str) -> dict:
    """The gains and settings a controller of :data:`CONTROLLERS` flies with, and the version of its flight, as data:
    what its records are made from."""
    from softland.control.baseline import BaselineController, BaselineGains
    from softland.control.lcvx import LcvxController, LcvxSettings
    from softland.control.navigated import POSITION_GAIN
    from softland.control.observer import ObserverController, ObserverGains

    cls, gains = {"baseline": (BaselineController, BaselineGains), "lcvx": (LcvxController, LcvxSettings),
                  "observer": (ObserverController, ObserverGains), "observer-navigated": (ObserverController, ObserverGains)}[name]
    out = {**to_dict(gains()), "version": cls.VERSION}
    return {**out, "navigation_position_gain": POSITION_GAIN} if name == "observer-navigated" else out


BOUND_NODES = 40  # converged to ~0.1% of the optimum (tests/test_optimal.py)
BOUNDS_VERSION = 1  # of the fuel-bound records (KeyedRecords): bump when the bound's problem changes


def cache_dir(kind: str) -> Path:
    """Where solved problems of one kind are kept: $SOFTLAND_CACHE/kind, default ~/.cache/softland/kind."""
    return Path(os.environ.get("SOFTLAND_CACHE", "~/.cache/softland")).expanduser() / kind


def plan_cache():
    """The precision task's plans kept in ``$SOFTLAND_CACHE/plans`` (:class:`~softland.optimal.PlanCache`)
    for every process that flies the same landers: robustness cells, a study's trials (those of one
    seed and lander count start their training episodes alike, and all fly the same validation and
    Table 5 landers), a sweep's trials."""
    from softland.optimal import PlanCache

    return PlanCache(cache_dir("plans"))


def bound_cache_dir() -> Path:
    """Where :func:`fuel_bounds` keeps its solves, besides a study's own ``bounds/``."""
    return cache_dir("bounds")


def _bound_records(kind: str, study_dir: Path | None) -> list[KeyedRecords]:
    """The ``kind`` records of a study's own directory, where there is one, then of the user's cache:
    read in that order, a solve kept in both (a second study of the same landers solves nothing)."""
    dirs = dict.fromkeys([*([Path(study_dir)] if study_dir else []), bound_cache_dir()])
    return [KeyedRecords(d, kind, BOUNDS_VERSION) for d in dirs]


def _stored(records: list[KeyedRecords], inputs: dict, implausible):
    """The first of ``records`` that answers ``inputs``, kept in those before it too; None if none does."""
    for i, r in enumerate(records):
        result = r.load(inputs, implausible)
        if result is not None:
            for earlier in records[:i]:
                earlier.save(inputs, result)
            return result
    return None


def _bound_inputs(scenario: ScenarioConfig, episodes: int, seed: int) -> dict:
    """What fixes the landers' initial states and their bound (no kernel: the initial states come
    from the NumPy reset whatever steps them)."""
    relevant = {k: to_dict(getattr(scenario, k)) for k in ("world", "initial", "reference", "limits")}
    relevant["lander"] = main_engine_inputs(scenario.lander)  # the bound is the main thrusters' (3-DOF)
    relevant["t_final"] = scenario.sim.t_final
    for name in ("plan_thrust_margin", "plan_position_gain"):  # how landers track their plans: neither initial states nor the bound
        relevant["reference"].pop(name)
    return {"scenario": relevant, "seed": seed, "episodes": episodes, "nodes": BOUND_NODES}


def _bound_starts(scenario: ScenarioConfig, episodes: int, seed: int) -> np.ndarray:
    """The initial states of the landers that :func:`run_episodes` flies for (scenario, episodes,
    seed), drawn about Eq. (31)'s field in every reference mode, without any plan solved."""
    draw = ScenarioConfig(lander=scenario.lander, world=scenario.world, sim=scenario.sim, wind=scenario.wind,
                          reference=dataclasses.replace(scenario.reference, mode="guidance", plan_position_gain=0.0), initial=scenario.initial)
    _, info = VectorLanderEnv(episodes, draw).reset(seed=seed)
    return info["truth"].state


def _bound_optima(scenario: ScenarioConfig, starts: np.ndarray) -> list:
    """The convex fuel optimum (:class:`~softland.optimal.Plan`, None where no landing is feasible) from each start."""
    from softland.optimal import fuel_bound_problem

    problem = fuel_bound_problem(scenario, BOUND_NODES)
    return [problem.solve_free_time(s[POS], s[VEL], s[MASS], (2.0, scenario.sim.t_final)) for s in starts]


def fuel_bounds(scenario: ScenarioConfig, episodes: int, seed: int, cache_dir: Path | None = None) -> np.ndarray:
    """The convex fuel bound (kg) of each lander that :func:`run_episodes` flies
    for (scenario, episodes, seed); NaN where no landing is feasible. Kept in ``cache_dir`` (a
    study's ``bounds/``) and the user's cache: only what fixes the initial states and the bound
    enters the key."""
    inputs = _bound_inputs(scenario, episodes, seed)
    records = _bound_records("fuel-bounds", cache_dir)

    def implausible(result) -> str | None:
        b = result.get("fuel_bound_kg") if isinstance(result, dict) else None
        if not isinstance(b, list) or len(b) != episodes:
            return f"expected {episodes} bounds, got {len(b) if isinstance(b, list) else type(b).__name__}"
        bad = [x for x in b if x is not None and not (isinstance(x, (int, float)) and 0.0 < x <= scenario.lander.fuel_mass)]
        return f"bounds outside (0, fuel mass {scenario.lander.fuel_mass} kg]: {bad[:3]}" if bad else None

    stored = _stored(records, inputs, implausible)
    if stored is None:
        plans = _bound_optima(scenario, _bound_starts(scenario, episodes, seed))
        stored = {"fuel_bound_kg": [None if p is None else float(p.fuel) for p in plans]}
        for r in records:
            r.save(inputs, stored)
    return np.array([np.nan if b is None else b for b in stored["fuel_bound_kg"]], dtype=float)


def optimum_tracks(scenario: ScenarioConfig, episodes: int, seed: int, landers: int, cache_dir: Path | None = None) -> list:
    """The positions (nodes x 3, m) of the first ``landers`` landers' fuel optima of :func:`fuel_bounds`
    (None where no landing is feasible), for drawing them; kept as the bounds are."""
    inputs = {**_bound_inputs(scenario, episodes, seed), "landers": landers}
    records = _bound_records("optimum-tracks", cache_dir)
    starts = _bound_starts(scenario, episodes, seed)[:landers]

    def implausible(result) -> str | None:
        tracks = result["position_m"]
        if len(tracks) != landers:
            return f"expected {landers} tracks, got {len(tracks)}"
        for j, track in enumerate(tracks):
            if track is not None and not (np.shape(track)[1:] == (3,) and np.isfinite(track).all()
                                          and np.allclose(track[0], starts[j, POS], rtol=0, atol=1e-3)):
                return f"lander {j}'s track is not finite positions from its initial position"
        return None

    stored = _stored(records, inputs, implausible)
    if stored is None:
        stored = {"position_m": [None if p is None else p.position.tolist() for p in _bound_optima(scenario, starts)]}
        for r in records:
            r.save(inputs, stored)
    return [None if t is None else np.asarray(t, dtype=float) for t in stored["position_m"]]


def _require_optimal(needed: bool) -> None:
    if needed:
        try:
            import clarabel  # noqa: F401
            import cvxpy  # noqa: F401
        except ImportError:
            raise ValueError("the convex guidance needs the optimal extra: pip install 'softland-rl[optimal]' (cvxpy, clarabel)") from None


def rollout_episodes(env, policy: Policy, episodes: int, seed: int) -> list[tuple[float, int]]:
    """(return, length) of the first ``episodes`` episodes that a batched env's envs finish from reset(seed)."""
    env = EpisodeStatistics(env)
    obs, _ = env.reset(seed=seed)
    done: list[tuple[float, int]] = []
    while len(done) < episodes:
        obs, _, terminated, truncated, info = env.step(policy(obs))
        done += [(float(info["episode_return"][i]), int(info["episode_length"][i])) for i in np.flatnonzero(terminated | truncated)]
    return done[:episodes]


def gym_episodes(env_id: str, policy: Policy, episodes: int, seed: int) -> list[tuple[float, int]]:
    """(return, length) of ``episodes`` episodes of a Gymnasium env, episode k from reset(seed + k),
    with the policy's actions in [-1, 1] scaled to the env's action box."""
    env = GymnasiumVectorEnv(env_id, 1)
    return [rollout_episodes(env, policy, 1, seed + k)[0] for k in range(episodes)]


def _evaluate_gym_policy(loaded, args) -> int:
    """A policy trained on a Gymnasium env: its returns on that env, with the env's action scaling."""
    returns = [r for r, _ in gym_episodes(loaded.gym_env, loaded, args.episodes, args.seed)]
    ret = {"mean": float(np.mean(returns)), "median": float(np.median(returns))}
    print(f"policy: {args.policy} on {loaded.gym_env}, {args.episodes} episodes, seed {args.seed}\n"
          f"  episode return: mean {ret['mean']:.2f}, median {ret['median']:.2f}")
    if args.json:
        write_json(args.json, {"gym_env": loaded.gym_env, "seed": args.seed, "episodes": args.episodes, "episode_return": ret,
                               "per_episode_return": returns})
    return 0


def main(argv: list[str] | None = None) -> int:
    ap = _parser()
    args = ap.parse_args(argv)
    if not 1 <= args.episodes <= 10**6:
        ap.error(f"--episodes must be in [1, 1000000], got {args.episodes}")
    if not 0 <= args.seed <= MAX_SEED:
        ap.error(f"--seed must be in [0, {MAX_SEED}], got {args.seed}")
    try:
        if args.json is not None:
            check_output_path(args.json, "--json", inputs=(args.policy, args.policy / "policy.pt" if args.policy else None))
        if args.dispersions and args.fuel_bound:
            raise ValueError("--fuel-bound solves the nominal lander's optimum: it does not combine with --dispersions")
        if args.controller or args.fuel_bound:
            _require_optimal(args.controller == "lcvx" or args.fuel_bound)
        if args.controller:
            scenario = load_scenario(args.scenario)
            make_policy, title = CONTROLLERS[args.controller], f"controller: {args.controller}"
        else:
            from softland.agents import resolve_device
            from softland.policy import load_policy

            loaded = load_policy(args.policy)
            loaded.actor.to(resolve_device(args.device))
            if loaded.gym_env is not None:
                if args.scenario or args.fuel_bound or args.dispersions:
                    raise ValueError(f"{args.policy} was trained on the Gymnasium env {loaded.gym_env}: "
                                     "--scenario, --dispersions and --fuel-bound are for lander policies")
                return _evaluate_gym_policy(loaded, args)
            scenario = load_scenario(args.scenario) if args.scenario else (loaded.scenario or load_scenario())
            loaded.check_scenario(scenario)
            make_policy, title = (lambda env: loaded), f"policy: {args.policy}"
        if args.dispersions:
            scenario = dataclasses.replace(scenario, dispersions=load_dispersions(args.dispersions))
            title += f", dispersions {args.dispersions}"
        if args.recovery:
            out = scenario.dispersions.engine_out
            if out.probability <= 0 or out.mode != "off":
                raise ValueError("--recovery needs a campaign whose thrusters fail off (dispersions engine_out.probability > 0, "
                                 f"mode 'off'), got probability {out.probability} and mode {out.mode!r}")
            from softland.control.recovery import recovering

            make_policy, title = recovering(make_policy), title + ", told of failed thrusters (recovery)"
        if args.controller:
            check_controller(args.controller, scenario)
    except (ValueError, OSError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    return _fly_and_report(args, scenario, make_policy, title)


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="python -m softland.evaluate", description=" ".join(__doc__.split("\n\n")[0].split()))
    ap.add_argument("--version", action="version", version=f"%(prog)s (softland) {__version__}")
    src = ap.add_mutually_exclusive_group(required=True)
    src.add_argument("--controller", choices=sorted(CONTROLLERS), help="a classical controller (lcvx needs the optimal extra)")
    src.add_argument("--policy", type=Path, help="a run directory or a policy file (.pt)")
    ap.add_argument("--episodes", type=int, default=100)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--scenario", type=str, help="scenario: a YAML file or a shipped name (default: the policy's own, else the paper's): "
                    + ", ".join(shipped_names("scenario")))
    ap.add_argument("--dispersions", type=str, help="a dispersion campaign, a YAML file or a shipped name: "
                    + ", ".join(shipped_names("campaign")) + "; every lander is drawn from it, from its own seed")
    ap.add_argument("--recovery", action="store_true",
                    help="tell the flier of a failed thruster: each lander is handed to the recovery guidance once its thruster is out")
    ap.add_argument("--json", type=Path, help="write the report, and every lander under per_episode, as JSON here")
    ap.add_argument("--device", default="cpu", help="where the policy network runs: cpu (default), cuda or auto")
    ap.add_argument("--fuel-bound", action="store_true",
                    help="solve every lander's convex fuel optimum and report fuel used / bound (needs the optimal extra)")
    return ap


def _fly_and_report(args: argparse.Namespace, scenario: ScenarioConfig, make_policy, title: str) -> int:
    """Fly the landers, print their report and write it as JSON where asked: 0, or 1 where the fuel bounds or the JSON meet an OS error."""
    results = run_episodes(scenario, make_policy, args.episodes, args.seed)
    if args.fuel_bound:
        try:
            results["fuel_bound"] = fuel_bounds(scenario, args.episodes, args.seed)
        except OSError as e:
            print(f"error: {e}", file=sys.stderr)
            return 1
    rep = summarize_landings(results)
    print(format_report(rep, f"{title}, {args.episodes} episodes, seed {args.seed}"))
    if args.json:
        try:
            write_json(args.json, {**rep, "per_episode": per_episode(results)})
        except OSError as e:
            print(f"error: {e}", file=sys.stderr)
            return 1
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except KeyboardInterrupt:
        print("interrupted: nothing was written", file=sys.stderr)
        sys.exit(130)
