"""Fly one landing and draw it (needs Pillow, and matplotlib for the summary figure).

    python -m softland.visualize --policy results/policies/sac-tuned_seed0.pt --seed 3 --out landing.gif
    python -m softland.visualize --controller baseline --seed 3 --out landing.png

``.gif`` or ``.mp4`` (the ``render`` extra's imageio-ffmpeg): the frames of ``render_mode="rgb_array"``,
one per control period, in real time. ``.png``: a summary figure of the flight: its ground
track at equal scale, coloured by altitude, velocity against v_ref, the six thrusts and the attitude.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from softland.checkpoint import CheckpointError, WriteError, check_output_path, write_bytes_atomic
from softland.config import shipped_names
from softland.control.privileged import act
from softland.env.outcome import OUTCOME_NAMES
from softland.env.vector import VectorLanderEnv
from softland.scenario import ScenarioConfig
from softland.sim.dynamics import QUAT, VEL
from softland.sim.rotation import dcm_earth_to_body, euler_from_quat
from softland.version import __version__

FORMATS = (".gif", ".mp4", ".png")


@dataclass(frozen=True)
class Flight:
    """One landing: states and v_ref at t_0..t_T, the thrust of each of the T control periods."""

    scenario: ScenarioConfig
    time: np.ndarray  # (T+1,) s
    state: np.ndarray  # (T+1, 14)
    v_ref: np.ndarray  # (T+1, 3)
    thrust: np.ndarray  # (T, 6) N
    outcome: str


def _v_ref(state: np.ndarray, obs: np.ndarray) -> np.ndarray:
    """v_ref from the observation's dv_b = C_e^b (v - v_ref) (Eq. 37)."""
    return state[VEL] - dcm_earth_to_body(state[None, QUAT])[0].T @ obs[:3]


def fly(scenario: ScenarioConfig, make_policy, seed: int) -> Flight:
    """Fly lander ``seed`` (lander 0 of ``run_episodes(..., seed)``) once with ``make_policy(env)``."""
    env = VectorLanderEnv(1, scenario)
    policy = make_policy(env)
    obs, info = env.reset(seed=seed)
    truth = info["truth"]
    states, v_ref, thrust, times = [truth.state[0].copy()], [_v_ref(truth.state[0], obs[0])], [], [0.0]
    while True:
        obs, _, terminated, truncated, info = env.step(act(policy, obs, truth))
        truth = info["truth"]
        thrust.append(info["thrust"][0].copy())
        if terminated[0] or truncated[0]:
            state, last_obs, outcome = info["final_state"][0], info["final_obs"][0], OUTCOME_NAMES[int(info["outcome"][0])]
            times.append(float(info["flight_time"][0]))
        else:
            state, last_obs, outcome = truth.state[0].copy(), obs[0], None
            times.append(float(truth.time[0]))
        states.append(state)
        v_ref.append(_v_ref(state, last_obs))
        if outcome is not None:
            return Flight(scenario, np.array(times), np.array(states), np.array(v_ref), np.array(thrust), outcome)


def frames(flight: Flight):
    """The rendered frame (H, W, 3) of each state of the flight."""
    from softland.env.render import FrameRenderer

    renderer = FrameRenderer(flight.scenario)
    zero = np.zeros(flight.thrust.shape[1])
    for k, state in enumerate(flight.state):
        yield renderer.draw(state, flight.thrust[k - 1] if k else zero, flight.state[: k + 1, :3], flight.time[k])


def write_animation(flight: Flight, out: Path) -> None:
    import io

    from PIL import Image

    fps = 1.0 / flight.scenario.sim.dt
    if out.suffix == ".gif":
        images = [Image.fromarray(f) for f in frames(flight)]
        images += [images[-1]] * int(fps)  # hold the last frame a second
        buf = io.BytesIO()
        images[0].save(buf, format="GIF", save_all=True, append_images=images[1:], duration=int(1000 / fps), loop=0)
        write_bytes_atomic(out, [buf.getvalue()])
        return
    import imageio.v2 as imageio  # .mp4: imageio-ffmpeg's own ffmpeg (the render extra)

    out.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=out.parent, prefix=f".{out.name}.") as private:  # a fresh 0700 directory: no name to plant a link at
        tmp = Path(private) / "video.mp4"
        with imageio.get_writer(tmp, fps=fps, macro_block_size=8) as writer:
            for f in frames(flight):
                writer.append_data(f)
        os.replace(tmp, out)


def summary_figure(flight: Flight, out: Path) -> None:
    """The flight's ground track, velocity against v_ref, thrusts and attitude, in a 2 x 2 grid."""
    import io

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = flight_figure(flight)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    plt.close(fig)
    write_bytes_atomic(out, [buf.getvalue()])


def flight_figure(flight: Flight):
    """:func:`summary_figure`'s figure. The path is drawn as its ground track at equal scale on
    both axes, coloured by altitude: a 3D view of a 340 m descent that ends metres from the
    target shows neither its height nor its miss at one scale."""
    import matplotlib.pyplot as plt

    t, s = flight.time, flight.state
    fig = plt.figure(figsize=(10, 7.5), layout="constrained")
    ax = fig.add_subplot(2, 2, 1)
    path = ax.scatter(s[:, 0], s[:, 1], c=s[:, 2], s=6, cmap="viridis")
    fig.colorbar(path, ax=ax, label="altitude (m)")
    ax.scatter([s[0, 0]], [s[0, 1]], color="k", marker="o", s=30, label="start")
    ax.scatter([0], [0], color="C3", marker="x", s=40, label="target")
    ax.set(xlabel="x (m)", ylabel="y (m)", aspect="equal", title=f"ground track: {flight.outcome}, "
           f"{np.hypot(s[-1, 0], s[-1, 1]):.1f} m from the target")
    ax.legend(loc="best", fontsize=8)
    ax = fig.add_subplot(2, 2, 2)
    for i, name in enumerate("xyz"):
        ax.plot(t, s[:, 3 + i], color=f"C{i}", label=f"v_{name}")
        ax.plot(t, flight.v_ref[:, i], color=f"C{i}", ls="--", lw=1, label=f"v_ref,{name}")
    ax.set(xlabel="t (s)", ylabel="m/s", title="velocity (solid) against v_ref (dashed)")
    ax.legend(ncol=2, fontsize=7)
    ax = fig.add_subplot(2, 2, 3)
    lander = flight.scenario.lander
    for i in range(flight.thrust.shape[1]):
        ax.step(t[1:], flight.thrust[:, i], where="pre", lw=1, label=f"T{i + 1}")
    ax.axhline(lander.t_min, color="k", lw=0.5, ls=":")
    ax.axhline(lander.t_max, color="k", lw=0.5, ls=":")
    ax.set(xlabel="t (s)", ylabel="N", title=f"thrusts (fuel used {lander.wet_mass - s[-1, 13]:.1f} kg)")
    ax.legend(ncol=3, fontsize=7)
    ax = fig.add_subplot(2, 2, 4)
    euler = np.degrees(euler_from_quat(s[:, QUAT]))
    for i, name in enumerate(("roll", "pitch", "yaw")):
        ax.plot(t, euler[:, i], label=name)
    ax.set(xlabel="t (s)", ylabel="deg", title="attitude")
    ax.legend(fontsize=8)
    return fig


def main(argv: list[str] | None = None) -> int:
    from softland.evaluate import CONTROLLERS
    from softland.runconfig import MAX_SEED

    ap = argparse.ArgumentParser(prog="python -m softland.visualize", description=" ".join(__doc__.split("\n\n")[0].split()))

    ap.add_argument("--version", action="version", version=f"%(prog)s (softland) {__version__}")
    src = ap.add_mutually_exclusive_group(required=True)
    src.add_argument("--policy", type=Path, help="a policy file or a run directory")
    src.add_argument("--controller", choices=sorted(CONTROLLERS))
    ap.add_argument("--scenario", type=str, help="scenario: a YAML file or a shipped name ("
                    + ", ".join(shipped_names("scenario")) + "; default: the policy's own, or the paper's)")
    ap.add_argument("--seed", type=int, default=0, help="which lander: lander 0 of evaluate's --seed")
    ap.add_argument("--out", type=Path, required=True, help="landing.gif, landing.mp4 or landing.png")
    args = ap.parse_args(argv)
    if args.out.suffix not in FORMATS:
        ap.error(f"--out must end in one of {', '.join(FORMATS)}, got {args.out.name!r}")
    if not 0 <= args.seed <= MAX_SEED:
        ap.error(f"--seed must be in [0, {MAX_SEED}], got {args.seed}")
    if args.out.suffix == ".mp4":
        try:
            import imageio_ffmpeg  # noqa: F401
        except ImportError:
            print("error: --out .mp4 needs the render extra (pip install 'softland-rl[render]'); or write a .gif", file=sys.stderr)
            return 2
    from softland.config import ConfigError
    from softland.scenario import load_scenario

    try:
        check_output_path(args.out, "--out", inputs=(args.policy, args.scenario))
        scenario = load_scenario(args.scenario) if args.scenario else None
        if args.policy:
            from softland.policy import load_policy

            policy = load_policy(args.policy)
            if policy.scenario is None:
                raise CheckpointError(f"{args.policy} was trained on the Gymnasium env {policy.gym_env}, not on the lander")
            scenario = scenario or policy.scenario
            policy.check_scenario(scenario)
            make_policy = lambda env: policy  # noqa: E731
        else:
            from softland.evaluate import _require_optimal

            _require_optimal(args.controller == "lcvx")
            scenario = scenario or load_scenario()
            make_policy = CONTROLLERS[args.controller]
        flight = fly(scenario, make_policy, args.seed)
        (write_animation if args.out.suffix in (".gif", ".mp4") else summary_figure)(flight, args.out)
    except (CheckpointError, ConfigError, WriteError, OSError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except ImportError as e:  # Pillow, matplotlib or imageio missing
        print(f"error: {args.out.suffix} needs the render and plots extras (pip install 'softland-rl[render,plots]'): {e}", file=sys.stderr)
        return 2
    s = flight.state[-1]
    print(f"{args.out}: {flight.outcome} after {flight.time[-1]:.1f} s, {np.hypot(s[0], s[1]):.1f} m from the target, "
          f"{np.linalg.norm(s[VEL]):.2f} m/s, {scenario.lander.wet_mass - s[13]:.1f} kg of fuel")
    return 0


if __name__ == "__main__":
    sys.exit(main())
