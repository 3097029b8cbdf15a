"""`sweep.npz`: what a sweep learned and every cell's outcome, kept beside sweep.json so
that a clip (`python -m mjxbal.render --from`) replays the sweep's own controllers on
its own pushes without training them again."""
from __future__ import annotations

import dataclasses
import pickle
from typing import Any

import jax
import numpy as np

from mjxbal.files import write_npz
from mjxbal.runner.sweep import SweepResult


@dataclasses.dataclass
class SavedSweep:
    """The grid, each controller's survival per cell (directions, impulses[, learners])
    and the trained pytree every cell read (`SweepSpec.train`'s first output)."""

    directions_deg: np.ndarray
    impulses: np.ndarray
    survived: dict[str, np.ndarray]
    shared: Any


def save(path: str, result: SweepResult) -> None:
    """Write `result`'s grid, each controller's survival and trained pytree to `path` (atomically). The
    pytree's structure is kept as a pickled `PyTreeDef`: restoring it needs mjxbal
    importable, and, like any pickle, a file from a source one trusts."""
    leaves, treedef = jax.tree.flatten(result.shared)
    arrays = {"directions_deg": result.directions_deg, "impulses": result.impulses,
              "treedef": np.frombuffer(pickle.dumps(treedef), np.uint8)}
    arrays |= {f"survived/{c}": result.survived(c) for c in result.controllers()}
    arrays |= {f"shared/{i}": np.asarray(x) for i, x in enumerate(leaves)}
    write_npz(path, arrays)


def load(path: str) -> SavedSweep:
    """The `SavedSweep` in `path`; OSError/ValueError/KeyError if it is missing or not one."""
    with np.load(path, allow_pickle=False) as f:
        treedef = pickle.loads(f["treedef"].tobytes())
        leaves = [f[f"shared/{i}"] for i in range(treedef.num_leaves)]
        survived = {k.split("/", 1)[1]: f[k] for k in f.files if k.startswith("survived/")}
        return SavedSweep(f["directions_deg"], f["impulses"], survived,
                          jax.tree.unflatten(treedef, leaves))
