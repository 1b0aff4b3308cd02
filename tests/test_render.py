"""Seeing a landing: frames drawn from the state, Gymnasium's RecordVideo, softland.visualize."""

from pathlib import Path

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")
pytest.importorskip("PIL")

import softland  # noqa: E402,F401
from softland.env.render import BODY, PLUME, FrameRenderer  # noqa: E402
from softland.scenario import load_scenario  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def _pixels(frame, colour, width=None):
    mask = (frame == np.array(colour, dtype=np.uint8)).all(axis=2)
    if width is not None:
        mask[:, width:] = False  # the side view only
    rows, cols = np.nonzero(mask)
    return rows, cols


def _state(x, z, tilt_deg=0.0):
    from softland.sim.rotation import quat_from_euler

    s = np.zeros(14)
    s[0], s[2], s[13] = x, z, 1700.0
    s[6:10] = quat_from_euler(np.zeros(1), np.radians([tilt_deg]), np.zeros(1))[0]
    return s


def test_the_lander_is_drawn_where_its_state_says_and_its_plumes_scale_with_thrust():
    r = FrameRenderer(load_scenario())
    lander = load_scenario().lander
    centres = {}
    for x, z in ((-90.0, 250.0), (60.0, 120.0), (0.0, 30.0)):
        rows, cols = _pixels(r.draw(_state(x, z), np.full(6, lander.t_min), np.zeros((0, 3)), 0.0), BODY, r.side)
        want_col, want_row = r.side_px(x, z)
        assert abs(cols.mean() - want_col) < 3 and abs(rows.mean() - want_row) < 3, (x, z)
        centres[(x, z)] = cols.mean(), rows.mean()
    low = len(_pixels(r.draw(_state(0, 200), np.full(6, lander.t_min), np.zeros((0, 3)), 0.0), PLUME)[0])
    high = len(_pixels(r.draw(_state(0, 200), np.full(6, lander.t_max), np.zeros((0, 3)), 0.0), PLUME)[0])
    assert high > 1.5 * low > 0
    level = _pixels(r.draw(_state(0, 200), np.zeros(6), np.zeros((0, 3)), 0.0), BODY, r.side)
    tilted = _pixels(r.draw(_state(0, 200, 40.0), np.zeros(6), np.zeros((0, 3)), 0.0), BODY, r.side)
    assert np.ptp(tilted[0]) > np.ptp(level[0]) + 5  # pitched 40 deg, the box stands taller in the side view


def test_rgb_array_frames_follow_the_episode_and_record_video_writes_them(tmp_path):
    pytest.importorskip("moviepy")
    import imageio.v2 as imageio

    env = gym.make("softland/Lander6DOF-v0", render_mode="rgb_array")
    env.reset(seed=2)
    first = env.render()
    for _ in range(10):
        env.step(np.full(6, -1.0, dtype=np.float32))  # least thrust: falls
    later = env.render()
    assert first.shape == (480, 720, 3) and first.dtype == np.uint8
    r = env.unwrapped._renderer
    s = env.unwrapped.core.state[0]
    rows, cols = _pixels(later, BODY, r.side)
    assert abs(rows.mean() - r.side_px(s[0], s[2])[1]) < 3  # drawn at its altitude now, lower than at first
    assert rows.mean() > _pixels(first, BODY, r.side)[0].mean() + 5

    video = gym.wrappers.RecordVideo(gym.make("softland/Lander6DOF-v0", render_mode="rgb_array"), str(tmp_path), episode_trigger=lambda e: True,
                                     disable_logger=True)
    video.reset(seed=4)
    done = False
    while not done:
        *_, terminated, truncated, _ = video.step(np.full(6, -1.0, dtype=np.float32))
        done = terminated or truncated
    video.close()
    (mp4,) = tmp_path.glob("*.mp4")
    frames = list(imageio.get_reader(mp4).iter_data())  # (list() of the reader itself takes its infinite len)
    assert len(frames) > 20 and np.abs(frames[0].astype(int) - frames[-1].astype(int)).max() > 50


def test_visualize_writes_an_animation_and_a_summary_of_one_landing(tmp_path, capsys):
    pytest.importorskip("matplotlib")
    from PIL import Image

    from softland import visualize
    from softland.policy import load_policy

    path = ROOT / "results" / "policies" / "sac-tuned_seed0.pt"
    assert visualize.main(["--policy", str(path), "--seed", "3", "--out", str(tmp_path / "landing.gif")]) == 0
    assert "landed after" in capsys.readouterr().out
    policy = load_policy(path)
    flight = visualize.fly(policy.scenario, lambda env: policy, 3)
    assert flight.outcome == "landed" and flight.state[-1, 2] < 1.0
    gif = Image.open(tmp_path / "landing.gif")
    assert gif.n_frames == len(flight.state)  # a frame per state (Pillow merges the copies that hold the last one)
    first = np.asarray(gif.convert("RGB"))
    gif.seek(gif.n_frames - 1)
    assert np.abs(np.asarray(gif.convert("RGB")).astype(int) - first).max() > 50
    assert visualize.main(["--controller", "baseline", "--seed", "3", "--out", str(tmp_path / "landing.png")]) == 0
    assert Image.open(tmp_path / "landing.png").size[0] >= 800
    track = visualize.flight_figure(flight).axes[0]  # the path at one scale on both axes, its altitude in colour
    assert track.get_aspect() == 1.0 and track.get_xlabel() == "x (m)" and track.get_ylabel() == "y (m)"
    np.testing.assert_allclose(track.collections[0].get_array(), flight.state[:, 2])
    with pytest.raises(SystemExit):
        visualize.main(["--controller", "baseline", "--out", str(tmp_path / "landing.txt")])
    assert not (tmp_path / "landing.txt").exists()


def test_human_mode_shows_each_step_in_its_window(monkeypatch):
    pytest.importorskip("matplotlib")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    monkeypatch.setattr(plt, "pause", lambda interval: None)  # no real-time wait in a test
    env = gym.make("softland/Lander6DOF-v0", render_mode="human")
    twin = gym.make("softland/Lander6DOF-v0", render_mode="rgb_array")
    env.reset(seed=6)
    twin.reset(seed=6)
    for _ in range(5):
        env.step(np.full(6, -0.5, dtype=np.float32))
        twin.step(np.full(6, -0.5, dtype=np.float32))
    np.testing.assert_array_equal(env.unwrapped._window.get_array(), twin.render())
    env.close()
    assert env.unwrapped._window is None
