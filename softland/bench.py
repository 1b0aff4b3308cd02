"""Benchmarks (speed targets live here, never in tests).

    python -m softland.bench sim [--dispersions F] [--json OUT]   env-steps/s for N = 1, 64, 1024, 4096 (NumPy and numba
                                                         steps); one Gymnasium env
                                                         against LunarLanderContinuous-v3
    python -m softland.bench update [--algo ...] [--batch B] [--threads T] [--json OUT]   gradient updates/s, FLOPs, matmul fraction
    python -m softland.bench train [--steps N] [--json OUT]     end-to-end SAC env-steps/s vs Stable-Baselines3
    python -m softland.bench train --config FILE [--json OUT]   one run of FILE: env-steps/s, updates/s, and the
                                                         wall-clock until it lands 95% of validation landers
    python -m softland.bench bound [--landers N] [--json OUT]   convex fuel-bound solve times (median, p95)

Each figure is the median of several repeats in one process, single thread.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

from softland.checkpoint import check_output_path, write_json
from softland.config import shipped_names
from softland.version import __version__


def _median_rate(fn, count: int, repeats: int) -> float:
    rates = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        rates.append(count / (time.perf_counter() - t0))
    return statistics.median(rates)


def bench_sim(sizes=(1, 64, 1024, 4096), steps_per_env: int = 20000, repeats: int = 5, dispersions: Path | None = None) -> list[dict]:
    """env-steps/s of VectorLanderEnv for each N, with the step (softland.env.kernel) interpreted and,
    where numba is installed, compiled, in the same run; with ``dispersions`` (a campaign file) both
    again under that campaign."""
    import dataclasses

    from softland.env import kernel as compiled
    from softland.env.vector import VectorLanderEnv
    from softland.scenario import load_dispersions, load_scenario

    kernels = ("python", "numba") if compiled.AVAILABLE else ("python",)
    cases = [(k, None) for k in kernels]
    if dispersions is not None:
        dispersed = dataclasses.replace(load_scenario(), dispersions=load_dispersions(dispersions))
        cases += [(k, dispersed) for k in kernels]
    rows = []
    for kernel, scenario in cases:
        label = kernel if scenario is None else f"{kernel}, dispersed"
        for n in sizes:
            env = VectorLanderEnv(n, scenario, kernel=kernel)
            env.reset(seed=0)
            steps = max(20, steps_per_env // n) if n > 1 else 5000
            if kernel == "python":  # interpreted: 4-6 times slower than compiled at one lander, ~140 at thousands
                steps = max(5, steps // 10)
            rng = np.random.default_rng(0)
            actions = rng.uniform(-0.2, 0.2, size=(16, n, 6))

            def run(env=env, steps=steps, actions=actions):
                for i in range(steps):
                    env.step(actions[i % 16])

            run()  # warm up (and compile)
            rate = _median_rate(run, steps * n, repeats)
            rows.append({"kernel": kernel, "dispersed": scenario is not None, "num_envs": n, "steps_per_s": rate})
            print(f"{label:16s} N={n:5d}: {rate:12,.0f} env-steps/s", flush=True)
    return rows


def bench_single_env(steps: int = 5000, repeats: int = 5) -> dict:
    """Steps per second of one Gymnasium env: softland's single lander and, in the same run,
    Gymnasium's LunarLanderContinuous-v3 (Box2D; the bench extra), both stepped with random
    actions and reset at episode ends."""
    import gymnasium as gym

    import softland  # noqa: F401  (registers the id)

    out = {}
    for env_id in ("softland/Lander6DOF-v0", "LunarLanderContinuous-v3"):
        try:
            env = gym.make(env_id)
        except (gym.error.DependencyNotInstalled, ImportError) as e:
            print(f"{env_id}: not measured ({' '.join(str(e).split())[:80]})", flush=True)
            continue
        env.reset(seed=0)
        actions = np.random.default_rng(0).uniform(-0.3, 0.3, size=(64, *env.action_space.shape)).astype(np.float32)

        def run(env=env, actions=actions):
            for i in range(steps):
                *_, terminated, truncated, _ = env.step(actions[i % 64])
                if terminated or truncated:
                    env.reset()

        run()
        out[env_id] = _median_rate(run, steps, repeats)
        print(f"{env_id:28s} {out[env_id]:10,.0f} steps/s (one env, gymnasium.make)", flush=True)
    return out


def bench_bound(landers: int = 50) -> dict:
    """Solve times of the convex fuel bound (40 nodes): one fixed-final-time solve and the free
    final-time search, over the initial states of ``landers`` validation landers."""
    from softland.env.vector import VectorLanderEnv
    from softland.optimal import fuel_bound_problem
    from softland.scenario import load_scenario

    scenario = load_scenario()
    starts = VectorLanderEnv(landers, scenario).reset(seed=31337)[1]["truth"].state
    problem = fuel_bound_problem(scenario)
    fixed, free, fuel = [], [], []
    for s in starts:
        t0 = time.perf_counter()
        problem.solve(s[0:3], s[3:6], s[13], 20.0)
        t1 = time.perf_counter()
        plan = problem.solve_free_time(s[0:3], s[3:6], s[13])
        t2 = time.perf_counter()
        fixed.append(t1 - t0)
        free.append(t2 - t1)
        fuel.append(plan.fuel if plan is not None else np.nan)
    out = {"landers": landers, "fixed_time_s": {"median": float(np.median(fixed)), "p95": float(np.percentile(fixed, 95))},
           "free_time_s": {"median": float(np.median(free)), "p95": float(np.percentile(free, 95))},
           "fuel_kg": {"median": float(np.nanmedian(fuel)), "p95": float(np.nanpercentile(fuel, 95))}}
    print(f"fixed final time: median {out['fixed_time_s']['median'] * 1e3:.1f} ms, p95 {out['fixed_time_s']['p95'] * 1e3:.1f} ms")
    print(f"free final time:  median {out['free_time_s']['median']:.3f} s, p95 {out['free_time_s']['p95']:.3f} s")
    print(f"bound: median {out['fuel_kg']['median']:.1f} kg, p95 {out['fuel_kg']['p95']:.1f} kg")
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m softland.bench", description=" ".join(__doc__.split("\n\n")[0].split()))
    ap.add_argument("--version", action="version", version=f"%(prog)s (softland) {__version__}")
    sub = ap.add_subparsers(dest="what", required=True)
    p = sub.add_parser("sim", help="simulator env-steps/s")
    p.add_argument("--dispersions", type=str, help="also measure both steps under this campaign: a file or a shipped name ("
                   + ", ".join(shipped_names("campaign")) + ")")
    p.add_argument("--json", type=Path)
    p = sub.add_parser("update", help="gradient updates/s of each algorithm")
    p.add_argument("--algo", nargs="+", default=["ddpg", "td3", "sac"], choices=["ddpg", "td3", "sac"])
    p.add_argument("--batch", type=int, default=256, help="samples per update (Tables 2-4: 256)")
    p.add_argument("--threads", type=int, default=1, help="torch threads (train.torch_threads)")
    p.add_argument("--json", type=Path)
    p = sub.add_parser("train", help="end-to-end SAC training env-steps/s, softland vs Stable-Baselines3; or one run of --config")
    p.add_argument("--steps", type=int, default=3000)
    p.add_argument("--env", default="softland/Lander6DOF-v0")
    p.add_argument("--config", type=str, help="a run config file: time it to 95%% of validation landers")
    p.add_argument("--episodes", type=int, default=100, help="with --config: validation landers per check (seed 31337)")
    p.add_argument("--run-dir", type=Path, help="with --config: where it trains (default: a temporary directory)")
    p.add_argument("--json", type=Path)
    p = sub.add_parser("bound", help="convex fuel-bound solve times")
    p.add_argument("--landers", type=int, default=50)
    p.add_argument("--json", type=Path)
    args = ap.parse_args(argv)

    import torch

    torch.set_num_threads(1)
    if args.what == "sim":
        result = {"batched": bench_sim(dispersions=args.dispersions), "single_env": bench_single_env()}
    elif args.what == "bound":
        result = bench_bound(args.landers)
    elif args.what == "update":
        from softland.bench_agents import bench_update

        if not (1 <= args.batch <= 65536 and 1 <= args.threads <= 256):
            ap.error(f"--batch must be in [1, 65536] and --threads in [1, 256], got {args.batch} and {args.threads}")
        torch.set_num_threads(args.threads)
        result = bench_update(args.algo, batch=args.batch)
    elif args.config is not None:
        import tempfile

        from softland.bench_agents import bench_config
        from softland.config import ConfigError

        try:
            if args.json is not None:
                check_output_path(args.json, "--json")
            with tempfile.TemporaryDirectory(prefix="softland-bench-") as tmp:
                result = bench_config(args.config, args.run_dir or Path(tmp) / "run", args.episodes)
        except (ConfigError, ValueError, OSError) as e:
            print(f"error: {e}", file=sys.stderr)
            return 2
    else:
        from softland.bench_agents import bench_train

        result = bench_train(args.env, args.steps)
    if args.json:
        write_json(args.json, result)
    return 0


if __name__ == "__main__":
    sys.exit(main())
