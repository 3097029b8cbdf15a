"""Drawing a clip: each recorded state replayed into a native `MjData` (kinematics only),
drawn by MuJoCo's own `mujoco.Renderer` from a camera that follows the robot side-on to
the push, with the push drawn as an arrow while it acts; the controllers' panels side by
side under a caption. `MUJOCO_GL` picks the GL back end (egl or osmesa headless)."""
from __future__ import annotations

import math
from typing import Any, Sequence

import mujoco
import numpy as np
from PIL import Image, ImageDraw, ImageFont

from mjxbal.render.episode import Episode

ARROW_RGBA = np.array([0.9, 0.1, 0.1, 1.0], np.float32)
CAPTION_H = 44          # px of the caption strip above the panels
LABEL_H = 36            # px of each panel's label strip below it
HOLD = 0.6              # s the clip goes on after the last episode has ended


def _root_body(model: mujoco.MjModel) -> int:
    """The body the camera follows: the first one on a free joint (0 for a fixed base)."""
    free = np.flatnonzero(model.jnt_type == mujoco.mjtJoint.mjJNT_FREE)
    return int(model.jnt_bodyid[free[0]]) if free.size else 0


class Painter:
    """Draws one model's states from a camera looking across the push direction."""

    def __init__(self, model: mujoco.MjModel, width: int, height: int, direction_deg: float):
        model.vis.global_.offwidth = max(model.vis.global_.offwidth, width)
        model.vis.global_.offheight = max(model.vis.global_.offheight, height)
        self.model, self.data = model, mujoco.MjData(model)
        self.renderer = mujoco.Renderer(model, height, width)
        self.root = _root_body(model)
        self.camera = mujoco.MjvCamera()
        self.camera.azimuth = direction_deg + 90.0   # the push runs left to right
        self.camera.elevation = -12.0
        self.direction = math.radians(direction_deg)
        self.height: float | None = None

    def _pose(self, ep: Episode, k: int) -> None:
        d = self.data
        d.qpos[:] = ep.qpos[k]
        if self.model.nmocap:
            d.mocap_pos[:], d.mocap_quat[:] = ep.mocap_pos[k], ep.mocap_quat[k]
        mujoco.mj_kinematics(self.model, d)
        mujoco.mj_comPos(self.model, d)

    def _aim(self) -> None:
        if self.root == 0:        # a fixed base: the whole model, from where it stands
            self.height = 0.5 * float(self.model.stat.extent)
            self.camera.distance = 3.0 * self.height
            self.camera.lookat[:] = self.model.stat.center
            return
        com = self.data.subtree_com[self.root]
        if self.height is None:   # fixed at the first frame, so a fall is seen as one
            self.height = float(max(com[2], 0.05))
            self.camera.distance = 3.2 * self.height + 0.4
        self.camera.lookat[:] = (com[0], com[1], 0.8 * self.height)

    def _arrow(self, force: np.ndarray) -> None:
        """The push as an arrow ending at the pushed body, while it acts."""
        norms = np.linalg.norm(force, axis=1)
        body = int(np.argmax(norms))
        scene = self.renderer.scene
        if norms[body] <= 0 or scene.ngeom >= scene.maxgeom:
            return
        unit = force[body] / norms[body]
        tip = self.data.xipos[body] - unit * 0.15 * self.height   # short of the body
        tail = tip - unit * 0.9 * self.height
        geom = scene.geoms[scene.ngeom]
        mujoco.mjv_initGeom(geom, mujoco.mjtGeom.mjGEOM_ARROW, np.zeros(3), np.zeros(3),
                            np.zeros(9), ARROW_RGBA)
        mujoco.mjv_connector(geom, mujoco.mjtGeom.mjGEOM_ARROW, 0.04 * self.height, tail, tip)
        geom.emission = 0.7   # bright whatever the lighting
        scene.ngeom += 1

    def draw(self, ep: Episode, k: int) -> np.ndarray:
        """The image (height, width, 3) of episode `ep`'s recorded state `k`."""
        self._pose(ep, k)
        self._aim()
        self.renderer.update_scene(self.data, self.camera)
        self._arrow(ep.force[k])
        return self.renderer.render()

    def close(self) -> None:
        self.renderer.close()


def _font(size: int) -> Any:
    try:
        return ImageFont.load_default(size=size)
    except TypeError:   # Pillow < 10.1: a fixed-size bitmap font
        return ImageFont.load_default()


def compose(panels: Sequence[np.ndarray], episodes: Sequence[Episode], t: float,
            title: str) -> np.ndarray:
    """The panels side by side, each labelled with its controller and how it stands at
    time `t`, under the caption `title` and the clock."""
    h, w = panels[0].shape[:2]
    canvas = Image.new("RGB", (w * len(panels), CAPTION_H + h + LABEL_H), "white")
    pen = ImageDraw.Draw(canvas)
    pen.text((8, 4), title, fill="black", font=_font(15))
    pen.text((8, 24), f"t = {t:4.2f} s", fill="dimgray", font=_font(13))
    for i, (img, ep) in enumerate(zip(panels, episodes, strict=True)):
        canvas.paste(Image.fromarray(img), (i * w, CAPTION_H))
        status = f"fell at t = {ep.end_time:.2f} s" if ep.failed else "survived"
        colour = ("firebrick" if t >= ep.end_time else "black") if ep.failed else "darkgreen"
        pen.text((i * w + 8, CAPTION_H + h + 2), ep.label, fill="black", font=_font(13))
        pen.text((i * w + 8, CAPTION_H + h + 18), status, fill=colour, font=_font(13))
    return np.asarray(canvas)


def clip(model: mujoco.MjModel, episodes: Sequence[Episode], direction_deg: float,
         title: str, fps: float, size: tuple[int, int], max_frames: int = 0) -> list[np.ndarray]:
    """The clip's frames at `fps` until the last episode has ended, and `HOLD` s more
    (`max_frames` > 0: at most that many); each episode's latest recorded state at or
    before the frame's time."""
    duration = min(max(ep.end_time for ep in episodes) + HOLD,
                   max(float(ep.time[-1]) for ep in episodes))
    times = np.arange(0.0, duration + 1e-9, 1.0 / fps)
    if max_frames:
        times = times[:max_frames]
    painters = [Painter(model, size[0], size[1], direction_deg) for _ in episodes]
    frames = []
    try:
        for t in times:
            panels = [p.draw(ep, max(int(np.searchsorted(ep.time, t, "right")) - 1, 0))
                      for p, ep in zip(painters, episodes, strict=True)]
            frames.append(compose(panels, episodes, float(t), title))
    finally:
        for p in painters:
            p.close()
    return frames
