"""The four demonstrations after the paper's Fig. 4, as the teacher's intended path on the
board (u along the face to the robot's right, v up, metres from the board's origin) and the normal force the
teacher presses with, sampled at `SAMPLES` points over each one's duration.

The paper gives the shapes only as pictures; these are ours in its spirit: (a) large and
smooth loops, (b) a large figure-eight, (c) a fast zigzag with sharp turns, (d) spot
cleaning in a small area. Each starts at the origin at rest (a one-second raised-cosine
fade-in) and presses with 10-20 N, the paper's range."""
from __future__ import annotations

import numpy as np

NAMES = ("large_smooth", "large", "fast_sharp", "spot")
TITLES = {"large_smooth": "(a) large, smooth", "large": "(b) large",
          "fast_sharp": "(c) fast, sharp turns", "spot": "(d) spot cleaning"}
DURATION = {"large_smooth": 20.0, "large": 20.0, "fast_sharp": 12.0, "spot": 10.0}
SAMPLES = 1000    # points of the teacher's path (the record is resampled to 500 after)
FADE_S = 1.0


def _triangle(x: np.ndarray) -> np.ndarray:
    """A unit triangle wave of period 1 (sharp turns), 0 at x = 0."""
    return 2.0 * np.abs(2.0 * ((x + 0.25) % 1.0) - 1.0) - 1.0


def path(name: str, pace: float = 1.0) -> tuple[np.ndarray, np.ndarray, float]:
    """(path (SAMPLES, 3) in the board's frame with n = 0, normal force (SAMPLES,) in N,
    duration in s) of demonstration `name`, its motion `pace` times as fast (the same
    shape gone over `pace` times as often; the force and the duration unchanged)."""
    duration = DURATION[name]
    t = np.linspace(0.0, duration, SAMPLES)
    w = 2 * np.pi / duration
    u, v = _shape(name, pace * t, w)
    force = _force(name, t, w)
    fade = np.where(t < FADE_S, 0.5 - 0.5 * np.cos(np.pi * t / FADE_S), 1.0)
    uv = np.stack([u, v], 1) * fade[:, None]
    return np.concatenate([uv, np.zeros((SAMPLES, 1))], 1), force * fade, duration


def peak_speed(name: str, pace: float = 1.0) -> float:
    """The intended path's peak hand speed (m/s) after the fade-in."""
    p, _, duration = path(name, pace)
    t = np.linspace(0.0, duration, SAMPLES)
    speed = np.linalg.norm(np.gradient(p, t, axis=0), axis=1)
    return float(speed[t > FADE_S].max())


def pace_for(name: str, speed: float) -> float:
    """The pace at which demonstration `name`'s intended path peaks at `speed` m/s (the
    speed is proportional to the pace after the fade-in)."""
    return speed / peak_speed(name)


def _shape(name: str, t: np.ndarray, w: float) -> tuple[np.ndarray, np.ndarray]:
    """The path's (u, v) at motion time t, m."""
    if name == "large_smooth":
        return (0.06 * np.sin(5 * w * t),
                0.035 * (np.cos(5 * w * t) - 1.0) + 0.02 * np.sin(w * t))
    if name == "large":
        return 0.06 * np.sin(4 * w * t), 0.035 * np.sin(8 * w * t)
    if name == "fast_sharp":
        return 0.05 * _triangle(t / 1.5), 0.03 * np.sin(w * t)
    if name == "spot":
        return 0.015 * np.sin(10 * w * t), 0.015 * (np.cos(10 * w * t) - 1.0)
    raise ValueError(f"unknown demonstration {name!r}; known: {', '.join(NAMES)}")


def _force(name: str, t: np.ndarray, w: float) -> np.ndarray:
    """The normal force the teacher presses with at time t, N."""
    return {"large_smooth": lambda: 15.0 + 4.0 * np.sin(3 * w * t),
            "large": lambda: 15.0 + 5.0 * np.sin(2 * w * t),
            "fast_sharp": lambda: 16.0 + 3.0 * np.cos(4 * w * t),
            "spot": lambda: 12.0 + 2.0 * np.sin(5 * w * t)}[name]()
