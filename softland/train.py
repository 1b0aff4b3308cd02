"""Train DDPG, TD3 or SAC.

    python -m softland.train --algo sac                       # experiments/sac-tuned.yaml: the SAC that lands
    python -m softland.train --algo sac --paper               # experiments/sac.yaml: Table 4 as printed
    python -m softland.train --algo td3 --steps 50000 --seed 1 --set agent.batch_size=128
    python -m softland.train --resume runs/sac-tuned-seed0   # continue exactly where it stopped
    python -m softland.train --algo sac --env Pendulum-v1     # any Gymnasium env with Box spaces (Table 4's agent)

Torch uses one thread per process by default (fastest for these small networks on
a 2-core machine); ``--set train.torch_threads=2`` changes it.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from softland.agents import ALGORITHMS
from softland.checkpoint import CheckpointError
from softland.config import ConfigError, apply_overrides, read_yaml, shipped_names
from softland.runconfig import default_config, from_mapping, load_run_config
from softland.rundir import DirectoryBusy
from softland.version import __version__


def parse_args(argv):
    ap = argparse.ArgumentParser(prog="python -m softland.train", description="Train DDPG, TD3 or SAC on the soft-landing task.")
    ap.add_argument("--version", action="version", version=f"%(prog)s (softland) {__version__}")
    ap.add_argument("--algo", choices=sorted(ALGORITHMS))
    ap.add_argument("--config", type=str, help="run config: a YAML file or a shipped name (default {algo}-tuned): "
                    + ", ".join(shipped_names("run config")))
    ap.add_argument("--paper", action="store_true", help="the paper's agent and scenario as printed: the shipped config named after "
                    "the algorithm (sac, td3, ddpg)")
    ap.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE", help="override a config key (repeatable)")
    ap.add_argument("--steps", type=int, help="total env steps (train.total_steps)")
    ap.add_argument("--seed", type=int, help="train.seed")
    ap.add_argument("--num-envs", type=int, help="landers collected together (train.num_envs)")
    ap.add_argument("--env", help="a Gymnasium id to train on instead of the lander, e.g. Pendulum-v1")
    ap.add_argument("--run-dir", type=Path, help="where to write (default runs/{config}-seed{seed}, or runs/{algo}-{Gymnasium id}-seed{seed})")
    ap.add_argument("--resume", type=Path, metavar="RUN_DIR", help="continue the run in RUN_DIR from its checkpoint")
    ap.add_argument("--device", default="cpu", help="cpu (default), cuda, or auto (cuda where torch sees a GPU)")
    ap.add_argument("--no-progress", action="store_true", help="no tqdm bar")
    args = ap.parse_args(argv)
    if not args.resume and not args.algo and not args.config:
        ap.error("give --algo, --config or --resume")
    if args.paper and (args.config or args.resume):
        ap.error("--paper picks experiments/{algo}.yaml: give it with --algo, not with --config or --resume")
    if args.resume and (args.config or args.algo or args.run_dir or args.env):
        ap.error("--resume continues the run's own config.yaml in RUN_DIR: --config, --algo, --run-dir and --env do not combine "
                 "with it (--steps and --set change what a resume may change)")
    return args


def _fit_warmup(cfg, steps: int | None, config_steps: int):
    """A run no longer than its random warm-up would make no update at all: with ``--steps`` below the
    warm-up, the warm-up keeps its share of the config's ``config_steps``, and says so; else a warning."""
    import dataclasses

    tc = cfg.train
    if tc.init_from is not None or tc.total_steps > tc.warmup_steps:
        return cfg
    if steps is None:
        print(f"softland: warning: train.total_steps {tc.total_steps} is within the warm-up of {tc.warmup_steps} random steps: "
              "no update will be made", file=sys.stderr)
        return cfg
    warmup = max(1, tc.warmup_steps * steps // config_steps) if config_steps > tc.warmup_steps else max(1, steps // 20)
    print(f"softland: --steps {steps} is within the warm-up of {tc.warmup_steps} random steps: the warm-up is {warmup} "
          f"here (its share of the config's {config_steps} steps)", file=sys.stderr)
    return dataclasses.replace(cfg, train=dataclasses.replace(tc, warmup_steps=warmup))


def _finished_at(run_dir: Path) -> int | None:
    """The step a run finished at (its summary.json, written only once the policy is delivered)."""
    import json

    try:
        return int(json.loads((run_dir / "summary.json").read_text())["step"])
    except (OSError, ValueError, KeyError, TypeError):
        return None


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    overrides = list(args.overrides)
    for flag, key in ((args.steps, "train.total_steps"), (args.seed, "train.seed"), (args.num_envs, "train.num_envs")):
        if flag is not None:
            overrides.append(f"{key}={flag}")
    if args.env:  # a Gymnasium env instead of the lander of the run config
        overrides += [f"gym_env={args.env}", "env=null"]
    try:
        if args.resume:
            run_dir = args.resume
            if not (run_dir / "checkpoint.pt").is_file():
                raise CheckpointError(f"{run_dir} holds no checkpoint.pt to resume")
            cfg = from_mapping(apply_overrides(read_yaml(run_dir / "config.yaml"), overrides))
        else:
            # the tuned configs are tuned for the lander: another env starts from Tables 2-4 as printed
            paper = args.paper or bool(args.env)
            cfg = load_run_config(args.config, overrides, args.algo, paper=paper)
            if args.steps is not None and args.steps <= cfg.train.warmup_steps:
                own = load_run_config(args.config, [o for o in overrides if not o.startswith("train.total_steps=")], args.algo, paper=paper)
                cfg = _fit_warmup(cfg, args.steps, own.train.total_steps)
            else:
                cfg = _fit_warmup(cfg, None, cfg.train.total_steps)
            # named after what differs: the Gymnasium env, or the lander's run config (sac-precision)
            name = f"{cfg.algo}-{cfg.gym_env.replace('/', '-')}" if cfg.gym_env else Path(args.config or default_config(cfg.algo, paper)).stem
            run_dir = args.run_dir or Path("runs") / f"{name}-seed{cfg.train.seed}"
        from softland.trainer import Trainer

        trainer = Trainer(cfg, run_dir, resume=bool(args.resume), progress=not args.no_progress, device=args.device)
    except (ConfigError, CheckpointError, DirectoryBusy, OSError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    if args.resume and trainer.step >= cfg.train.total_steps and _finished_at(run_dir) == trainer.step:
        trainer.lock.release()
        print(f"softland: the run in {run_dir} finished at step {trainer.step}: nothing to do "
              f"(pass --steps above {trainer.step} to train it further)")
        return 0
    if args.resume:
        print(f"softland: resuming {cfg.algo} ({cfg.gym_env or 'lander'}) in {run_dir} from step {trainer.step} of {cfg.train.total_steps}")
    else:
        print(f"softland: training {cfg.algo} ({cfg.gym_env or 'lander'}) for {cfg.train.total_steps} steps into {run_dir}")
    print(f"  watch it: tensorboard --logdir {run_dir / 'tb'}")
    try:
        summary = trainer.run()
    except OSError as e:  # a full disk or a read-only directory: what is on disk stays as it was
        print(f"error: {e if e.filename is None else f'cannot write {e.filename}: {e.strerror}'}", file=sys.stderr)
        return 1
    if not summary["finished"]:
        print(f"stopped at step {summary['step']}; checkpoint saved. Continue with: python -m softland.train --resume {run_dir}")
        return 130
    print(f"done: {summary['episodes']} episode{'' if summary['episodes'] == 1 else 's'}; policy at {run_dir / 'policy.pt'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
