"""The `ars` sweep: the lower-body controller alone (arms held) against the arm rotation
strategy learned by tabular Q-learning, over a grid of push directions and impulses.

Two training protocols:
- `shared` (default): one Q-table learned by many envs in parallel over random pushes
  (direction uniform on the circle, impulse uniform on [0, max]), then evaluated
  greedily on the whole grid. One controller for every push, as a robot would carry,
  and its cost does not grow with the grid.
- `per-push`: the paper's protocol, one Q-table learned per (direction, impulse) cell
  with a single env, evaluated on its own cell.
"""
from __future__ import annotations

import dataclasses
import time
from functools import partial
from typing import Callable

import jax
import jax.numpy as jnp
import numpy as np

from mjxbal import envs, loops
from mjxbal.agents import Discretiser, QLearningConfig
from mjxbal.batching import chunked_vmap
from mjxbal.envs.base import PushParams
from mjxbal.sweep import grid

CONTROLLERS = ("baseline", "ars")
LABELS = {"baseline": "lower body only (arms held)", "ars": "with ARS (Q-learning)"}
POLICIES = ("shared", "per-push")


@dataclasses.dataclass(frozen=True)
class SweepSettings:
    """What to sweep and how hard to train."""

    directions: int = 12
    resolution: float = 1.0
    max_impulse: float = 60.0
    episodes: int = 4          # shared: episodes per env; per-push: episodes per cell
    envs: int = 256            # shared protocol: envs learning in parallel
    seed: int = 0
    policy: str = "shared"
    bins: int = 3              # discretiser cells per feature
    chunk: int = 256           # envs stepped per vmapped chunk


@dataclasses.dataclass
class SweepResult:
    directions_deg: np.ndarray
    impulses: np.ndarray
    survived: dict[str, np.ndarray]      # controller -> (directions, impulses)
    nonfinite: dict[str, int]            # controller -> episodes that blew up
    floor_contact: dict[str, int]        # controller -> episodes ended by a body on the floor
    env_steps: int                       # control steps simulated (train + evaluation)
    physics_steps: int
    compile_s: float
    run_s: float
    train_episodes: int


def discretiser(env, bins: int) -> Discretiser:
    scale = np.asarray(env.config.state_scale, np.float32)
    return Discretiser.make(-scale, scale, bins)


def _timed_compile(fn, *args):
    t0 = time.perf_counter()
    compiled = jax.jit(fn).lower(*args).compile()
    return compiled, time.perf_counter() - t0


def run(settings: SweepSettings, log: Callable[[str], None] = print) -> SweepResult:
    """Train and evaluate both controllers on the whole grid; all episodes of a phase
    run in one jitted, vmapped program."""
    s = settings
    env = envs.make("ars")
    disc = discretiser(env, s.bins)
    qcfg = QLearningConfig()
    dirs = grid.directions(s.directions)
    imps = grid.impulses(s.resolution, s.max_impulse)
    d_rad = np.repeat(np.deg2rad(dirs), len(imps)).astype(np.float32)
    j_all = np.tile(imps, len(dirs)).astype(np.float32)
    cells = jax.vmap(PushParams.make)(jnp.asarray(d_rad), jnp.asarray(j_all))
    n_cells = len(d_rad)
    k_train, k_eval = jax.random.split(jax.random.PRNGKey(s.seed))
    steps_per_env = s.episodes * env.max_steps
    compile_s = run_s = 0.0

    if s.policy == "shared":
        def random_push(key):
            k_dir, k_imp = jax.random.split(key)
            return PushParams.make(jax.random.uniform(k_dir, maxval=2 * jnp.pi),
                                   jax.random.uniform(k_imp, maxval=s.max_impulse))

        train = partial(loops.train_q, env, disc, qcfg, params_fn=random_push,
                        num_envs=s.envs, num_steps=steps_per_env, chunk_size=s.chunk)
        log(f"compiling shared Q-learning ({s.envs} envs x {steps_per_env} steps) ...")
        train_c, c = _timed_compile(train, k_train)
        compile_s += c
        t0 = time.perf_counter()
        q, stats = jax.block_until_ready(train_c(k_train))
        run_s += time.perf_counter() - t0
        evaluate = partial(loops.evaluate, env, disc, chunk_size=s.chunk)
        q_rows = q
        train_env_steps = s.envs * steps_per_env
    elif s.policy == "per-push":
        def train_cell(cell, key):
            return loops.train_q(env, disc, qcfg, key, lambda _: cell, 1, steps_per_env,
                                 chunk_size=1)

        train = lambda keys: chunked_vmap(train_cell, s.chunk)(cells, keys)  # noqa: E731
        keys = jax.random.split(k_train, n_cells)
        log(f"compiling per-push Q-learning ({n_cells} tables x {steps_per_env} steps) ...")
        train_c, c = _timed_compile(train, keys)
        compile_s += c
        t0 = time.perf_counter()
        q_rows, stats = jax.block_until_ready(train_c(keys))
        run_s += time.perf_counter() - t0
        stats = jax.tree.map(lambda x: x.sum(), stats)
        evaluate = partial(loops.evaluate, env, disc, q_per_row=True, chunk_size=s.chunk)
        train_env_steps = n_cells * steps_per_env
    else:
        raise ValueError(f"unknown policy {s.policy!r}; known: {', '.join(POLICIES)}")
    log(f"trained: {int(stats.episodes)} episodes, {int(stats.failures)} ended in a fall, "
        f"{run_s:.1f} s")

    log(f"compiling evaluation ({n_cells} pushes per controller) ...")
    eval_c, c = _timed_compile(evaluate, q_rows, jnp.bool_(False), cells, k_eval)
    compile_s += c
    survived, nonfinite, contact = {}, {}, {}
    for name, use_q in (("baseline", False), ("ars", True)):
        t0 = time.perf_counter()
        out = jax.block_until_ready(eval_c(q_rows, jnp.bool_(use_q), cells, k_eval))
        run_s += time.perf_counter() - t0
        survived[name] = np.asarray(out.survived).reshape(len(dirs), len(imps))
        nonfinite[name] = int(np.asarray(out.nonfinite).sum())
        contact[name] = int(np.asarray(out.floor_contact).sum())
        log(f"evaluated {name}: {int(survived[name].sum())}/{n_cells} pushes survived")

    env_steps = train_env_steps + 2 * n_cells * env.max_steps
    return SweepResult(directions_deg=dirs, impulses=imps, survived=survived,
                       nonfinite=nonfinite, floor_contact=contact, env_steps=int(env_steps),
                       physics_steps=int(env_steps * env.n_substeps), compile_s=compile_s,
                       run_s=run_s, train_episodes=int(stats.episodes))
