"""Drawing a clip: each recorded state replayed into a native `MjData` (kinematics only),
drawn by MuJoCo's own `mujoco.Renderer` from a camera that follows the robot side-on to
the push, with the push drawn as an arrow while it acts and a grid fixed to the floor
(so that motion reads against it); the controllers' panels side by side under a
caption. `MUJOCO_GL` picks the GL back end (egl or osmesa headless)."""
from __future__ import annotations

import dataclasses
import math
from typing import Any, Sequence

import mujoco
import numpy as np
from PIL import Image, ImageDraw, ImageFont

from mjxbal.render.episode import RUN_ON_S, Episode

ARROW_RGBA = np.array([0.9, 0.1, 0.1, 1.0], np.float32)
CAPTION_H = 44          # px of the caption strip above the panels
LABEL_H = 36            # px of each panel's label strip below it
HOLD = RUN_ON_S         # s the clip goes on after the last episode has ended (drawn on)
GRID_RGBA = np.array([0.7, 0.7, 0.75, 1.0], np.float32)
GRID_LINES = 8          # floor lines each side of the robot, each way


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

    def _floor_grid(self) -> None:
        """Lines on the floor plane z = 0 every half CoM height, fixed in the world
        around where the camera looks (the floor itself is one flat colour)."""
        scene, spacing = self.renderer.scene, 0.5 * self.height
        centre = np.round(np.asarray(self.camera.lookat[:2]) / spacing) * spacing
        half = GRID_LINES * spacing
        for axis in (0, 1):
            for i in range(-GRID_LINES, GRID_LINES + 1):
                if scene.ngeom >= scene.maxgeom:
                    return
                pos = np.array([centre[0], centre[1], 0.0005])
                pos[axis] += i * spacing
                size = np.array([half, half, 0.0005])
                size[axis] = 0.015 * spacing
                mujoco.mjv_initGeom(scene.geoms[scene.ngeom], mujoco.mjtGeom.mjGEOM_BOX,
                                    size, pos, np.eye(3).ravel(), GRID_RGBA)
                scene.ngeom += 1

    def draw(self, ep: Episode, k: int) -> np.ndarray:
        """The image (height, width, 3) of episode `ep`'s recorded state `k`."""
        self._pose(ep, k)
        self._aim()
        self.renderer.update_scene(self.data, self.camera)
        if self.root != 0:
            self._floor_grid()
        self._arrow(ep.force[k])
        return self.renderer.render()

    def close(self) -> None:
        self.renderer.close()


def through_floor(model: mujoco.MjModel, ep: Episode) -> Episode:
    """`ep` drawn no further than the first state after its end in which a geom of the
    robot has its centre below the floor: a body that only the failure test watches
    (no collision with the floor) would sink through it in the run-on, which is no
    longer the physics of a fall; from there the last state above the floor is held."""
    root = _root_body(model)
    if root == 0:
        return ep
    mine = np.flatnonzero(model.body_rootid[model.geom_bodyid] == root)
    data = mujoco.MjData(model)
    qpos = ep.qpos.copy()
    for k in np.flatnonzero(ep.time >= ep.end_time - 1e-6):   # the test may fire late too
        data.qpos[:] = qpos[k]
        mujoco.mj_kinematics(model, data)
        if k > 0 and (data.geom_xpos[mine, 2] < 0.0).any():
            qpos[k:] = qpos[k - 1]
            break
    return dataclasses.replace(ep, qpos=qpos)


def _font(size: int) -> Any:
    try:
        return ImageFont.load_default(size=size)
    except TypeError:   # Pillow < 10.1: a fixed-size bitmap font
        return ImageFont.load_default()


def _status(ep: Episode, t: float) -> tuple[str, str]:
    """A panel's status line at time `t` and its colour: a failed episode is drawn on
    past its failure test, which the line says from then on."""
    if not ep.failed:
        if ep.end_time < float(ep.time[-1]) and t >= ep.end_time:   # its own end (a goal)
            return (f"no failure to its end at t = {ep.end_time:.2f} s; simulated on",
                    "darkgreen")
        return "survived", "darkgreen"
    if t < ep.end_time:
        return "standing", "black"
    return f"fell at t = {ep.end_time:.2f} s (its failure test); simulated on", "firebrick"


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
        status, colour = _status(ep, t)
        pen.text((i * w + 8, CAPTION_H + h + 2), ep.label, fill="black", font=_font(13))
        pen.text((i * w + 8, CAPTION_H + h + 18), status, fill=colour, font=_font(13))
    return np.asarray(canvas)


def clip(model: mujoco.MjModel, episodes: Sequence[Episode], direction_deg: float,
         title: str, fps: float, size: tuple[int, int], max_frames: int = 0,
         hold: float = HOLD) -> list[np.ndarray]:
    """The clip's frames at `fps` until the last episode has ended, and `hold` s more
    (`max_frames` > 0: at most that many); each episode's latest recorded state at or
    before the frame's time."""
    duration = min(max(ep.end_time for ep in episodes) + hold,
                   max(float(ep.time[-1]) for ep in episodes))
    times = np.arange(0.0, duration + 1e-9, 1.0 / fps)
    if max_frames:
        times = times[:max_frames]
    episodes = [through_floor(model, ep) for ep in episodes]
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
