"""One RGB picture of a lander (``render_mode="rgb_array"``, ``softland.visualize``); needs Pillow.

The frame has three panels: a side view (x to the right, altitude up) with the trajectory so far,
the target and the lander drawn magnified at its position in its attitude, each thruster's plume
as long as its thrust; a top view (x, y) with a ring around the target; and the numbers.
"""

from __future__ import annotations

import numpy as np

from softland.scenario import ScenarioConfig
from softland.sim.dynamics import MASS, QUAT, VEL
from softland.sim.rotation import dcm_earth_to_body, euler_from_quat
from softland.sim.thrusters import thruster_directions, thruster_positions

BODY = (70, 110, 200)  # the lander's colour; tests find the lander by it
PLUME = (250, 150, 40)
TRAIL = (90, 90, 90)
TARGET = (200, 40, 40)
GROUND = (150, 120, 90)
SKY = (245, 245, 250)
RING_M = 10.0  # radius of the ring around the target in the top view


class FrameRenderer:
    """Draws frames of size ``(height, width, 3)`` for landers of ``scenario``."""

    def __init__(self, scenario: ScenarioConfig, width: int = 720, height: int = 480, zoom: float = 8.0):
        from PIL import ImageFont

        self.scenario, self.width, self.height, self.zoom = scenario, width, height, zoom
        ini = scenario.initial
        self.half_x = 1.6 * max(abs(ini.position_low[0]), abs(ini.position_high[0]), abs(ini.position_low[1]), abs(ini.position_high[1]), 20.0)
        self.top_z = 1.1 * ini.position_high[2]
        self.side = height  # the side view is a square of the full height on the left
        self.scale = self.side / max(2 * self.half_x, 1.05 * self.top_z)  # px per m, the same on both axes
        a, b, c = scenario.lander.size
        self.corners = np.array([[sx * a / 2, sy * b / 2, sz * c / 2] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
        self.edges = [(i, j) for i in range(8) for j in range(i + 1, 8) if bin(i ^ j).count("1") == 1]
        # nozzles drawn on the underside (the dynamics put them in the body's x-y plane: Eq. 3 has no z arm)
        self.nozzles = thruster_positions(scenario.lander) - np.array([0.0, 0.0, c / 2])
        self.directions = thruster_directions(scenario.lander)
        self.font = ImageFont.load_default()

    def side_px(self, x: np.ndarray, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Pixel column and row of world x and altitude z in the side view."""
        ground_row = self.side - 0.03 * self.side
        return self.side / 2 + np.asarray(x) * self.scale, ground_row - np.asarray(z) * self.scale

    def top_px(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        size = self.width - self.side
        s = size / (2 * self.half_x)
        return self.side + size / 2 + np.asarray(x) * s, size / 2 - np.asarray(y) * s

    def draw(self, state: np.ndarray, thrust: np.ndarray, trail: np.ndarray, time: float) -> np.ndarray:
        """The frame of one lander: ``state`` (14,), ``thrust`` (6,) N, ``trail`` (k, 3) positions so far."""
        from PIL import Image, ImageDraw

        img = Image.new("RGB", (self.width, self.height), SKY)
        d = ImageDraw.Draw(img)
        _, ground = self.side_px(0.0, 0.0)
        d.rectangle([0, ground, self.side, self.height], fill=GROUND)
        tx, tz = self.side_px(0.0, 0.0)
        d.polygon([(tx - 6, tz), (tx + 6, tz), (tx, tz - 8)], fill=TARGET)
        if len(trail) > 1:
            px, pz = self.side_px(trail[:, 0], trail[:, 2])
            d.line(list(zip(px.tolist(), pz.tolist())), fill=TRAIL, width=1)
        self._draw_lander(d, state, thrust)
        d.text((6, 6), f"side view; lander drawn {self.zoom:g}x", fill=(0, 0, 0), font=self.font)
        self._draw_top_view(d, state, trail)
        self._draw_numbers(d, state, time)
        return np.asarray(img)

    def _draw_lander(self, d, state, thrust) -> None:
        c_be = dcm_earth_to_body(state[None, QUAT])[0].T  # body -> earth
        cx, cz = self.side_px(state[0], state[2])
        k = self.zoom * self.scale  # px per body metre

        def project(body_points):
            w = body_points @ c_be.T
            return cx + w[:, 0] * k, cz - w[:, 2] * k

        px, pz = project(self.corners)
        for i, j in self.edges:
            d.line([(px[i], pz[i]), (px[j], pz[j])], fill=BODY, width=3)
        t_max = self.scenario.lander.t_max
        nx, nz = project(self.nozzles)
        ex, ez = project(self.nozzles - self.directions * (4.0 * np.asarray(thrust)[:, None] / t_max))  # 4 body-m at T_max
        for i in range(len(thrust)):
            d.line([(nx[i], nz[i]), (ex[i], ez[i])], fill=PLUME, width=2 + int(3 * thrust[i] / t_max))

    def _draw_top_view(self, d, state, trail) -> None:
        size = self.width - self.side
        d.rectangle([self.side, 0, self.width - 1, size - 1], outline=TRAIL, fill=(235, 235, 240))
        tx, ty = self.top_px(0.0, 0.0)
        r = RING_M * size / (2 * self.half_x)
        d.ellipse([tx - r, ty - r, tx + r, ty + r], outline=TARGET, width=1)
        d.line([(tx - 4, ty), (tx + 4, ty)], fill=TARGET)
        d.line([(tx, ty - 4), (tx, ty + 4)], fill=TARGET)
        if len(trail) > 1:
            px, py = self.top_px(trail[:, 0], trail[:, 1])
            d.line(list(zip(px.tolist(), py.tolist())), fill=TRAIL, width=1)
        lx, ly = self.top_px(state[0], state[1])
        d.ellipse([lx - 3, ly - 3, lx + 3, ly + 3], fill=BODY)
        d.text((self.side + 4, 4), f"top view, ring {RING_M:g} m", fill=(0, 0, 0), font=self.font)

    def _draw_numbers(self, d, state, time) -> None:
        lander = self.scenario.lander
        roll, pitch, _ = np.degrees(euler_from_quat(state[None, QUAT])[0])
        lines = [f"t          {time:6.1f} s", f"altitude   {state[2]:6.1f} m", f"distance   {np.hypot(state[0], state[1]):6.1f} m",
                 f"speed      {np.linalg.norm(state[VEL]):6.2f} m/s", f"vertical   {state[5]:6.2f} m/s",
                 f"roll/pitch {roll:5.1f} {pitch:5.1f} deg", f"fuel left  {state[MASS] - lander.dry_mass:6.1f} kg"]
        top = self.width - self.side
        for i, text in enumerate(lines):
            d.text((self.side + 10, top + 12 + 18 * i), text, fill=(0, 0, 0), font=self.font)
