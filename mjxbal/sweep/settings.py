"""The `ars` sweep's settings and their memory check, apart from the sweep itself so
that the command line can validate its arguments without importing JAX."""
from __future__ import annotations

import dataclasses

from mjxbal.sweep import grid

POLICIES = ("shared", "per-push")
N_FEATURES = 8
N_ACTIONS = 9
MAX_TABLE_BYTES = 4 << 30


@dataclasses.dataclass(frozen=True)
class SweepSettings:
    """What to sweep and how hard to train."""

    directions: int = 12
    resolution: float = 1.0
    max_impulse: float = 50.0
    episodes: int = 4          # shared: episodes per env; per-push: episodes per cell
    envs: int = 256            # shared protocol: envs learning in parallel
    seed: int = 0
    policy: str = "shared"
    bins: int = 5              # discretiser cells per feature
    chunk: int = 256           # envs stepped per vmapped chunk
    devices: int = 0           # JAX devices to spread pushes and training envs over (0: all)


def table_bytes(settings: SweepSettings) -> int:
    """Memory of the Q-tables the settings ask for (one, or one per grid cell)."""
    n_tables = 1
    if settings.policy == "per-push":
        n_tables = settings.directions * len(grid.impulses(settings.resolution,
                                                           settings.max_impulse))
    return n_tables * settings.bins ** N_FEATURES * N_ACTIONS * 4
