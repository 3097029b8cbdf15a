"""The push grid of a sweep and how its survival table turns into impulse ranges."""
from __future__ import annotations

from typing import Any

import numpy as np

from mjxbal.settings import impulse_count


def directions(n: int) -> np.ndarray:
    """`n` push directions evenly spaced over the circle, in degrees from +x (forward),
    counter-clockwise (90 = toward the robot's left)."""
    return np.arange(n) * (360.0 / n)


def impulses(resolution: float, max_impulse: float) -> np.ndarray:
    """Impulse magnitudes resolution, 2·resolution, ... up to max_impulse, in N·s."""
    return resolution * np.arange(1, impulse_count(resolution, max_impulse) + 1)


def push_cells(dirs_deg: np.ndarray, impulse_values: np.ndarray) -> Any:
    """The grid as one batched `PushTask`, direction-major: row i * len(impulses) + j
    pushes toward dirs_deg[i] with impulse_values[j] (what `largest_survived` reshapes)."""
    import jax
    import jax.numpy as jnp

    from mjxbal.envs.push import PushTask

    d_rad = np.repeat(np.deg2rad(dirs_deg), len(impulse_values)).astype(np.float32)
    j_all = np.tile(impulse_values, len(dirs_deg)).astype(np.float32)
    return jax.vmap(PushTask.make)(jnp.asarray(d_rad), jnp.asarray(j_all))


def first_failure(survived: np.ndarray) -> np.ndarray:
    """Per row of a (..., impulses) survival table of 0/1, the index of the first
    impulse not survived (the number of impulses when every one was)."""
    ok = np.asarray(survived) > 0.5
    return np.where(ok.all(-1), ok.shape[-1], np.argmin(ok, axis=-1))


def largest_survived(survived: np.ndarray, impulse_values: np.ndarray) -> np.ndarray:
    """Per direction (rows), the largest impulse below the first failure (0 when the
    smallest push already fails): the paper's protocol of raising the push 1 N·s at a
    time until the robot falls. `survived` is (directions, impulses) of 0/1."""
    first_fail = first_failure(survived)
    padded = np.concatenate([[0.0], np.asarray(impulse_values, float)])
    return padded[first_fail]


def survived_above_first_failure(survived: np.ndarray) -> np.ndarray:
    """Per direction, how many impulses above the first failure were survived anyway
    (a sign of a non-monotone response, reported rather than hidden)."""
    ok = np.asarray(survived) > 0.5
    first_fail = first_failure(ok)
    above = np.arange(ok.shape[1])[None, :] > first_fail[:, None]
    return (ok & above).sum(1)
