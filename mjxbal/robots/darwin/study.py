"""The `darwin` study: the paper's three experiments, each grid one vmapped program.

1. learning upright with the feet welded and the hips (then a few trials on the
   ankles): steps to the goal per trial, over `seeds` learners (`learning`);
2. the tables on the ankles, standing free and stepping in place on a board whose
   inclination changes: the offset against the board's angle over time (a slow sine),
   and the largest inclination held while the board tilts steadily;
3. walking onto ramps of 0 .. `max_slope` degrees, up and down, with random
   approaches: the fraction that walks the course without falling, gait alone against
   gait + RL.
"""
from __future__ import annotations

import dataclasses
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from mjxbal import envs
from mjxbal.batching import sharded_vmap
from mjxbal.envs.contract import Env
from mjxbal.envs.darwin.env import DarwinTask
from mjxbal.envs.darwin.gait import GaitParams
from mjxbal.envs.darwin.terrain import Terrain
from mjxbal.loops.rollout import rollout
from mjxbal.robots.darwin import learning
from mjxbal.robots.darwin.settings import DarwinStudySettings
from mjxbal.runner.pieces import Runner

STEP_LENGTH = 0.02            # m per step on the ramps: the gait's 0.07 m/s walk
RAMP_COURSE = 0.2             # m along the ramp the pelvis must pass
RAMP_TIME = 10.0              # s per ramp walk
BOARD_RATE = np.deg2rad(2.0)  # rad/s of the steadily tilting board
BOARD_TIME = 22.0             # s: the steady board reaches 44 degrees
FOLLOW_AMP = np.deg2rad(15.0)  # the slow board: +-15 degrees ...
FOLLOW_PERIOD = 20.0          # ... every 20 s ...
FOLLOW_TIME = 40.0            # ... for two periods


def episodes(runner: Runner, name: str, env: Env, tables: np.ndarray, tasks: DarwinTask,
             table_row: np.ndarray, use_rl: np.ndarray, key: jax.Array, chunk: int,
             devices: int, keep_steps: bool = False) -> Any:
    """One `env.max_steps` episode per row: row i runs table `table_row[i]` (gait + RL)
    where `use_rl[i]`, else the gait alone; checkpointed blocks of one program."""
    n = int(table_row.shape[0])

    def block(shared, task, row, rl, k):
        run = lambda t, r, f, kk: rollout(env, learning.correction(shared[r], f), kk, t,  # noqa: E731
                                          env.max_steps, keep_steps)
        return sharded_vmap(run, chunk, devices)(task, row, rl, k)

    rows = (tasks, jnp.asarray(table_row, jnp.int32), jnp.asarray(use_rl),
            jax.random.split(key, n))
    return runner.blocks(name, f"{name} block", block, jnp.asarray(tables), rows,
                         max(chunk, 1) * 4, env.max_steps)


@dataclasses.dataclass
class Rows:
    """A grid of episodes, one row each: which learner's table it runs (`table`),
    whether with the RL correction (`use_rl`) or the gait alone, and what varies: the
    board's tilt direction (`sign`), or the ramp's slope (degrees), direction (+1 up,
    -1 down) and where it starts (`edge`, m)."""

    table: np.ndarray
    use_rl: np.ndarray
    sign: np.ndarray | None = None
    slope_deg: np.ndarray | None = None
    direction: np.ndarray | None = None
    edge: np.ndarray | None = None


@dataclasses.dataclass
class BoardResult:
    """The slow sine (`follow`, per-step traces) and the steady tilt to the fall
    (`limit`, its rows in `rows`), at control period `dt` s."""

    follow: Any
    limit: Any
    rows: Rows
    dt: float


@dataclasses.dataclass
class RampResult:
    grid: Rows
    trace: Any


@dataclasses.dataclass
class DarwinStudy:
    """Everything the figures and the JSON report need (numpy)."""

    learning: learning.Learned
    parts: tuple[str, ...]
    optimal_steps: float
    board: BoardResult | None = None
    ramps: RampResult | None = None


def board_rows(seeds: int) -> Rows:
    """The steady-tilt rows: every learner and the gait alone, tilting each way."""
    rl = np.repeat(np.arange(seeds), 2)
    return Rows(table=np.concatenate([rl, [0, 0]]), use_rl=np.arange(2 * seeds + 2) < 2 * seeds,
                sign=np.tile([1.0, -1.0], seeds + 1))


def board(s: DarwinStudySettings, runner: Runner, tables: np.ndarray, key: jax.Array
          ) -> BoardResult:
    """Stepping in place on the board: the slow sine (per-step traces) and the steady
    tilt to the fall, for the first `board_seeds` learners and the gait alone."""
    k_follow, k_limit = jax.random.split(key)
    follow_env = envs.make("darwin", episode_time=FOLLOW_TIME)
    n = s.board_seeds
    terrain = Terrain.board(amp=FOLLOW_AMP, period=FOLLOW_PERIOD)
    tasks = jax.vmap(lambda _: DarwinTask.make(terrain=terrain))(jnp.arange(n + 1))
    follow = episodes(runner, "follow", follow_env, tables, tasks,
                      np.r_[np.arange(n), 0], np.arange(n + 1) < n, k_follow, s.chunk,
                      s.devices, keep_steps=True)
    limit_env = envs.make("darwin", episode_time=BOARD_TIME)
    rows = board_rows(n)
    tasks = jax.vmap(lambda sg: DarwinTask.make(terrain=Terrain.board(rate=sg * BOARD_RATE)))(
        jnp.asarray(rows.sign, jnp.float32))
    limit = episodes(runner, "tilt", limit_env, tables, tasks, rows.table, rows.use_rl,
                     k_limit, s.chunk, s.devices)
    return BoardResult(follow=follow, limit=limit, rows=rows, dt=follow_env.dt)


def ramp_grid(s: DarwinStudySettings, key: jax.Array) -> Rows:
    """Rows slope x direction x seed x controller; the ramp's start (0.05-0.15 m ahead)
    is drawn per (slope, direction, seed) and shared by both controllers."""
    slopes = np.arange(s.max_slope + 1, dtype=float)
    grid = np.stack(np.meshgrid(slopes, [1.0, -1.0], np.arange(s.ramp_seeds), [1, 0],
                                indexing="ij"), -1).reshape(-1, 4)
    edges = np.asarray(jax.random.uniform(key, (len(slopes), 2, s.ramp_seeds), minval=0.05,
                                          maxval=0.15))
    edge = np.repeat(edges.reshape(-1), 2)
    return Rows(slope_deg=grid[:, 0], direction=grid[:, 1], table=grid[:, 2].astype(int),
                use_rl=grid[:, 3] > 0, edge=edge)


def ramps(s: DarwinStudySettings, runner: Runner, tables: np.ndarray, key: jax.Array
          ) -> RampResult:
    """Walking onto every ramp, up and down, gait alone against gait + RL."""
    k_grid, k_run = jax.random.split(key)
    g = ramp_grid(s, k_grid)
    env = envs.make("darwin", episode_time=RAMP_TIME)

    def task(slope, edge):
        return DarwinTask.make(gait=GaitParams(step_length=STEP_LENGTH),
                               terrain=Terrain.ramp(slope, edge),
                               finish_x=edge + RAMP_COURSE * jnp.cos(slope))

    slope = jnp.asarray(np.deg2rad(g.slope_deg * g.direction), jnp.float32)
    tasks = jax.vmap(task)(slope, jnp.asarray(g.edge, jnp.float32))
    out = episodes(runner, "ramps", env, tables, tasks, g.table, g.use_rl, k_run,
                   s.chunk, s.devices)
    return RampResult(grid=g, trace=out)


def run(s: DarwinStudySettings, runner: Runner) -> DarwinStudy:
    """The three experiments (those in `s.parts`)."""
    k_learn, k_board, k_ramps = jax.random.split(jax.random.PRNGKey(s.seed), 3)
    learned = learning.learn(runner, k_learn, s.seeds, s.trials, s.transfer_trials,
                             s.max_trial_steps, s.segment, s.chunk, s.devices)
    out = DarwinStudy(learning=learned, parts=s.parts, optimal_steps=learning.optimal_steps())
    if "board" in s.parts:
        runner.log(f"board: {s.board_seeds} learners and the gait alone")
        out.board = board(s, runner, learned.tables, k_board)
    if "ramps" in s.parts:
        runner.log(f"ramps: 0-{s.max_slope} degrees up and down, {s.ramp_seeds} walks each")
        out.ramps = ramps(s, runner, learned.tables, k_ramps)
    return out
