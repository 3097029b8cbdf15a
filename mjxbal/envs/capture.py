"""A physics yardstick for push-recovery results: the linear inverted pendulum's
capture-point bound. A point-mass pendulum of height h standing on a support polygon
survives a push without stepping only while its capture point x + v/omega stays inside
the polygon (omega = sqrt(g/h)), so the largest survivable impulse toward direction
theta is about m * omega * d(theta), with d the distance from the CoM to the polygon's
edge along theta. Ankle and hip torques cannot beat it; arm swings (angular momentum)
can, a little."""
from __future__ import annotations

import mujoco
import numpy as np


def convex_hull(points: np.ndarray) -> np.ndarray:
    """Counter-clockwise hull of 2-D points (Andrew's monotone chain)."""
    pts = sorted(map(tuple, np.round(points, 9)))
    cross = lambda o, a, b: (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])  # noqa: E731
    lower, upper = [], []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1])


def distance_to_edge(hull: np.ndarray, origin: np.ndarray, theta: float) -> float:
    """Distance from `origin` (inside the hull) to its boundary along direction theta."""
    u = np.array([np.cos(theta), np.sin(theta)])
    best = np.inf
    for a, b in zip(hull, np.roll(hull, -1, axis=0), strict=True):
        e = b - a
        denom = u[0] * (-e[1]) + u[1] * e[0]  # solve origin + t u = a + s e
        if abs(denom) < 1e-12:
            continue
        w = a - origin
        t = (w[0] * (-e[1]) + w[1] * e[0]) / denom
        s = (u[0] * w[1] - u[1] * w[0]) / denom
        if t >= 0 and -1e-9 <= s <= 1 + 1e-9:
            best = min(best, t)
    return float(best)


def lip_bound(model: mujoco.MjModel, sole_geoms: list[str], root_body: str,
              directions_deg: np.ndarray) -> np.ndarray:
    """Capture-point impulse bound (N·s) per push direction, robot at its standing pose."""
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    body = model.body(root_body).id
    com = data.subtree_com[body]
    mass = model.body_subtreemass[body]
    omega = np.sqrt(-model.opt.gravity[2] / com[2])
    hull = convex_hull(np.array([data.geom_xpos[model.geom(g).id][:2] for g in sole_geoms]))
    return np.array([mass * omega * distance_to_edge(hull, com[:2], np.deg2rad(d))
                     for d in directions_deg])
