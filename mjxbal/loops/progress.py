"""The progress hook the training loops share, in brax's shape: `progress_fn(step,
metrics)` called between jitted segments of a run with the control steps taken so far
and the run's totals as floats. Segments draw the same per-step keys as one long scan,
so a run reported on is the same run, bit for bit, as one that is not."""
from __future__ import annotations

from typing import Any, Callable, Iterator

import jax

ProgressFn = Callable[[int, dict[str, float]], None]


def segments(num_steps: int, every: int | None) -> Iterator[tuple[int, int]]:
    """(start, stop) control-step ranges of `every` steps (default: a tenth of the run)
    covering `num_steps`; ValueError for a period below 1."""
    every = max(1, num_steps // 10) if every is None else every
    if every < 1:
        raise ValueError(f"progress_every is a number of control steps >= 1, got {every}")
    for start in range(0, num_steps, every):
        yield start, min(start + every, num_steps)


def refuse_traced(value: Any, loop: str) -> None:
    """ValueError when `value` is traced: a progress hook needs the loop called
    outside `jax.jit` (it jits its own segments), for numbers it can print."""
    if any(isinstance(x, jax.core.Tracer) for x in jax.tree.leaves(value)):
        raise ValueError(f"{loop}: progress_fn needs the call outside jax.jit (the loop "
                         "jits its own segments and reports between them)")


def floats(metrics: dict[str, Any]) -> dict[str, float]:
    """Each metric as a Python float."""
    return {k: float(v) for k, v in metrics.items()}
