"""Pieces of sweep bookkeeping every robot's sweep shares: compile timing, progress
lines, and splitting a grid into equal, padded blocks of work."""
from __future__ import annotations

import time
from collections.abc import Callable

import jax
import jax.numpy as jnp


def timed_compile(fn, *args):
    """`jax.jit(fn)` lowered and compiled for `args`, and the seconds it took."""
    t0 = time.perf_counter()
    compiled = jax.jit(fn).lower(*args).compile()
    return compiled, time.perf_counter() - t0


class Progress:
    """Per-piece progress lines with env steps/s and an ETA, timing kept outside jit."""

    def __init__(self, log: Callable[[str], None], what: str, total: int, steps_each: int):
        self.log, self.what, self.total, self.steps_each = log, what, total, steps_each
        self.done = 0
        self.seconds = 0.0

    def tick(self, seconds: float, index: int) -> None:
        self.done += 1
        self.seconds += seconds
        rate = self.done * self.steps_each / max(self.seconds, 1e-9)
        eta = (self.total - index - 1) * self.seconds / self.done
        self.log(f"{self.what} {index + 1}/{self.total}: {rate:,.0f} env steps/s, ETA {eta:.0f} s")


def split_blocks(n: int, chunk: int) -> list[tuple[int, int]]:
    """Split n rows into equal blocks of at most `chunk` (the last may be shorter)."""
    n_blocks = -(-n // chunk)
    size = -(-n // n_blocks)
    return [(i, min(i + size, n)) for i in range(0, n, size)]


def pad_rows(tree, size: int):
    """Pad the leading axis of every leaf to `size` rows by repeating the last row."""
    n = jax.tree.leaves(tree)[0].shape[0]
    if n == size:
        return tree
    return jax.tree.map(lambda x: jnp.concatenate([x, jnp.repeat(x[-1:], size - n, 0)]), tree)
