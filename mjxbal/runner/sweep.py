"""The impulse sweep of any robot: train what the robot's `SweepSpec` trains (as
checkpointed pieces), then evaluate every cell of the direction x impulse grid (in
checkpointed blocks), and hand back every controller's outcome per cell.

A robot supplies only its spec: its controllers, its training, how one cell is
evaluated and which columns its table has (see `SweepSpec`)."""
from __future__ import annotations

import dataclasses
import warnings
from functools import partial
from typing import Any, Protocol

import jax
import jax.numpy as jnp
import numpy as np

from mjxbal.batching import sharded_vmap
from mjxbal.cluster import to_host
from mjxbal.loops.rollout import Trace
from mjxbal.runner import grid
from mjxbal.runner.pieces import Runner


@dataclasses.dataclass
class SweepResult:
    """Every controller's outcome per cell, as numpy arrays shaped (directions,
    impulses, ...), what the training left for the report (`trained`), and timing."""

    directions_deg: np.ndarray
    impulses: np.ndarray
    outcomes: dict[str, Any]     # controller -> rollout.Trace of numpy arrays
    trained: dict[str, Any]      # the spec's training summary (numbers, for the meta)
    compile_s: float
    run_s: float
    shared: Any = None           # what the training made (the learned controllers)
    programs: dict[str, Any] = dataclasses.field(default_factory=dict)  # compile phases

    def survived(self, controller: str) -> np.ndarray:
        return np.asarray(self.outcomes[controller].survived)

    def controllers(self) -> list[str]:
        """The outcomes that are controllers' rollouts (`Trace`s), in order: a spec may
        return per-cell numbers beside them (the per-push protocol's training episodes)."""
        return [name for name, t in self.outcomes.items() if isinstance(t, Trace)]


@dataclasses.dataclass(frozen=True)
class Column:
    """One column of the sweep's table: a value per direction (JSON-ready Python
    values), its printed title and format, and a label if it is drawn on the polar
    plot (with `band`, a shaded range around it, e.g. over seeds)."""

    name: str
    values: list[Any]
    title: str = ""
    fmt: str = ".1f"
    polar_label: str | None = None
    band: tuple[list[float], list[float]] | None = None   # a drawn range (low, high)
    dashed: bool = False          # drawn as a bound (e.g. the capture point's), not a result


@dataclasses.dataclass(frozen=True)
class LearningCurve:
    """How a sweep's training went, for `learning.png` / `learning.csv`: a value per
    point of `x` (episodes, trials, segments) for each series (a median, quartiles,
    a rate), as a robot's `train` puts it in its summary under "learning_curve"."""

    x: list[float]
    x_label: str
    y_label: str
    series: dict[str, list[float]]

    @classmethod
    def over_learners(cls, values: np.ndarray, x_label: str, y_label: str,
                      start: int = 1) -> "LearningCurve":
        """The median and quartiles over learners of `values` (learners, points), NaN
        where a learner has no point; x counts from `start`."""
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)   # a column with no point
            q = np.nanpercentile(np.asarray(values, float), [50, 25, 75], axis=0)
        n = len(values)
        names = (f"median of {n} learners", "25th percentile", "75th percentile")
        return cls(x=[float(start + i) for i in range(q.shape[1])], x_label=x_label,
                   y_label=y_label,
                   series={k: [round(float(v), 4) for v in row] for k, row in zip(names, q, strict=True)})


class SweepSpec(Protocol):
    """What a robot's sweep supplies to the generic runner and report."""

    robot: str
    controllers: tuple[str, ...]   # keys of evaluate_cell's outcome dict
    labels: dict[str, str]         # controller -> what the plot and a clip call it
    mj_model: Any                  # the MuJoCo model the cells simulate (a clip draws it)
    metric_names: tuple[str, ...]  # the env's declared failure metrics, counted per controller
    block_cells: int               # grid cells per checkpointed block
    chunk: int                     # cells per vmapped chunk on each device
    devices: int
    note: str                      # printed after the table's header

    def train(self, runner: Runner, key: jax.Array) -> tuple[Any, dict[str, Any]]:
        """Train what the cells share; returns (a pytree every cell reads, a summary)."""
        ...

    def evaluate_cell(self, shared: Any, task: Any, key: jax.Array,
                      index: jax.Array) -> dict[str, Any]:
        """Every controller's `rollout.Trace` on one cell (`index`: its row number)."""
        ...

    def steps(self, result: SweepResult) -> tuple[int, int]:
        """Env steps and physics steps the sweep simulated (training + evaluation)."""
        ...

    def columns(self, result: SweepResult) -> list[Column]:
        ...

    def meta(self, result: SweepResult) -> dict[str, Any]:
        """The robot's own entries of `sweep.json`'s meta."""
        ...

    def cell_env_steps(self) -> int:
        """Env steps one cell's evaluation takes (for the progress lines)."""
        ...


@dataclasses.dataclass(frozen=True)
class Grid:
    """A sweep's cells, direction-major (row i * len(impulses) + j), each with its own
    evaluation key, and the training key: one function so that a clip replays exactly
    the episode the sweep evaluated."""

    directions_deg: np.ndarray
    impulses: np.ndarray
    cells: Any                 # a batched PushTask, one row per cell
    keys: jax.Array            # (cells, 2)
    train_key: jax.Array

    @classmethod
    def of(cls, settings: Any) -> "Grid":
        dirs = grid.directions(settings.directions)
        imps = grid.impulses(settings.resolution, settings.max_impulse)
        k_train, k_eval = jax.random.split(jax.random.PRNGKey(settings.seed))
        return cls(dirs, imps, grid.push_cells(dirs, imps),
                   jax.random.split(k_eval, len(dirs) * len(imps)), k_train)


def run(spec: SweepSpec, settings: Any, runner: Runner) -> SweepResult:
    """Train, then evaluate every cell of `settings`' grid, block by block."""
    g = Grid.of(settings)
    dirs, imps, n_cells = g.directions_deg, g.impulses, g.keys.shape[0]
    shared, trained = spec.train(runner, g.train_key)

    def evaluate_block(shared, tasks, keys, index):
        return sharded_vmap(partial(spec.evaluate_cell, shared), spec.chunk, spec.devices)(
            tasks, keys, index)

    rows = (g.cells, g.keys, jnp.arange(n_cells, dtype=jnp.int32))
    out = runner.blocks("eval", "push block", evaluate_block, shared, rows, spec.block_cells,
                        spec.cell_env_steps())
    shape = (len(dirs), len(imps))
    outcomes = jax.tree.map(lambda x: x.reshape(shape + x.shape[1:]), out)
    for name in spec.controllers:
        ok = int((np.asarray(outcomes[name].survived) > 0.5).sum())
        runner.log(f"evaluated {name}: {ok}/{np.asarray(outcomes[name].survived).size} "
                   "episodes survived")
    return SweepResult(directions_deg=dirs, impulses=imps, outcomes=outcomes,
                       trained=trained, compile_s=runner.compile_s, run_s=runner.run_s,
                       shared=jax.tree.map(np.asarray, to_host(shared)),
                       programs=dict(runner.programs))
