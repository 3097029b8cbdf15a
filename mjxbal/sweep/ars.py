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
import os
import time
from functools import partial
from typing import Callable

import jax
import jax.numpy as jnp
import numpy as np

from mjxbal import devices as jax_devices
from mjxbal import envs, loops
from mjxbal.agents import Discretiser, QLearningConfig
from mjxbal.batching import sharded_vmap
from mjxbal.envs.ars import SOLE_GEOMS
from mjxbal.envs.base import PushParams
from mjxbal.sweep import capture, grid
from mjxbal.sweep.settings import POLICIES, SweepSettings
from mjxbal.sweep.work import Progress, pad_rows, split_blocks, timed_compile

CONTROLLERS = ("baseline", "ars")
LABELS = {"baseline": "lower body only (arms held)", "ars": "with ARS (Q-learning)"}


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
    capture_bound: np.ndarray            # LIP capture-point impulse bound per direction


def random_push(max_impulse: float) -> Callable[[jax.Array], PushParams]:
    """A sampler of training pushes: direction uniform on the circle, impulse uniform
    on [0, max_impulse]."""
    def sample(key: jax.Array) -> PushParams:
        k_dir, k_imp = jax.random.split(key)
        return PushParams.make(jax.random.uniform(k_dir, maxval=2 * jnp.pi),
                               jax.random.uniform(k_imp, maxval=max_impulse))
    return sample


def discretiser(env, bins: int) -> Discretiser:
    scale = np.asarray(env.config.state_scale, np.float32)
    return Discretiser.make(-scale, scale, bins)


def run(settings: SweepSettings, out_dir: str, resume: bool = False,
        log: Callable[[str], None] = print) -> SweepResult:
    """Train and evaluate both controllers on the whole grid. Every piece of work is a
    jitted, vmapped program over many envs or pushes; finished pieces are checkpointed
    under `out_dir/.checkpoint` so that `resume` skips them."""
    from mjxbal.sweep.checkpoint import SweepCheckpoint

    s = settings
    env = envs.make("ars")
    disc = discretiser(env, s.bins)
    qcfg = QLearningConfig()
    dirs = grid.directions(s.directions)
    imps = grid.impulses(s.resolution, s.max_impulse)
    cells = grid.push_cells(dirs, imps)
    n_cells = len(dirs) * len(imps)
    k_train, k_eval = jax.random.split(jax.random.PRNGKey(s.seed))
    cell_keys = jax.random.split(k_eval, n_cells)
    train_keys = jax.random.split(k_train, n_cells)
    # Pessimistic start: an untried arm action is taken to be as bad as an immediate
    # fall, so the learned policy leaves "arms held" only where trying did better.
    q_init = env.config.reward_fail
    ckpt = SweepCheckpoint(os.path.join(out_dir, ".checkpoint"),
                           dataclasses.asdict(s) | {"robot": "ars"}, resume)
    compile_s = run_s = 0.0
    train_env_steps = 0
    train_episodes = 0
    # shared: both controllers of a block run as one batch of 2 x block rows
    blocks = split_blocks(n_cells, max(1, s.chunk // 2) if s.policy == "shared" else s.chunk)
    block_size = blocks[0][1] - blocks[0][0]

    def one_episode(q, use_q, push, key):
        return loops.episode(env, disc, q, use_q, push, key)

    if s.policy == "shared":
        push_fn = random_push(s.max_impulse)
        k_init, k_loop = jax.random.split(k_train)
        init = partial(loops.train_init, env, disc, params_fn=push_fn, num_envs=s.envs,
                       q_init=q_init)
        segment = partial(loops.train_segment, env, disc, qcfg, params_fn=push_fn,
                          num_steps=env.max_steps, chunk_size=s.chunk, devices=s.devices)
        log(f"compiling shared Q-learning ({s.envs} envs, {s.episodes} segments of "
            f"{env.max_steps} steps) ...")
        carry = jax.jit(init)(k_init)
        segment_c, c = timed_compile(segment, carry, k_loop)
        compile_s += c
        first = ckpt.get("train_segments", 0)
        if first:
            carry = ckpt.restore("train", carry)
            log(f"resumed training after segment {first}/{s.episodes}")
        progress = Progress(log, "train segment", s.episodes, s.envs * env.max_steps)
        for i in range(first, s.episodes):
            t0 = time.perf_counter()
            carry = jax.block_until_ready(segment_c(carry, jax.random.fold_in(k_loop, i)))
            dt = time.perf_counter() - t0
            run_s += dt
            ckpt.save("train", carry, train_segments=i + 1)
            progress.tick(dt, i)
        q = carry.q
        train_env_steps = s.envs * s.episodes * env.max_steps
        train_episodes = int(carry.stats.episodes)
        log(f"trained: {train_episodes} episodes, {int(carry.stats.failures)} ended in a fall")

        def evaluate_block(q, push, keys, _train_keys):
            # both controllers in one vmapped batch: one copy of the episode program
            both = lambda x: jnp.concatenate([x, x])  # noqa: E731
            use_q = jnp.repeat(jnp.array([False, True]), push.impulse.shape[0])
            out = sharded_vmap(lambda p, k, u: one_episode(q, u, p, k), s.chunk, s.devices)(
                jax.tree.map(both, push), both(keys), use_q)
            n = push.impulse.shape[0]
            return (jax.tree.map(lambda x: x[:n], out), jax.tree.map(lambda x: x[n:], out))
        lead = (q,)  # the block program's first argument: the one shared table
    elif s.policy == "per-push":
        def evaluate_block(_q, push, keys, tkeys):
            def cell(p, k, tk):
                table, stats = loops.train_q(env, disc, qcfg, tk, lambda _: p, 1,
                                             s.episodes * env.max_steps, chunk_size=1,
                                             q_init=q_init, devices=1)
                both = jax.vmap(lambda u: one_episode(table, u, p, k))(jnp.array([False, True]))
                return (jax.tree.map(lambda x: x[0], both), jax.tree.map(lambda x: x[1], both),
                        stats.episodes)
            base, ars, episodes = sharded_vmap(cell, s.chunk, s.devices)(push, keys, tkeys)
            return base, ars, episodes
        lead = (jnp.zeros(()),)  # unused: each cell learns its own table
        train_env_steps = n_cells * s.episodes * env.max_steps
    else:
        raise ValueError(f"unknown policy {s.policy!r}; known: {', '.join(POLICIES)}")

    # Pushes are independent rows, spread over the devices by `sharded_vmap` (which pads
    # a block to a whole number of rows per device); the table does not depend on it.
    n_dev = jax_devices.resolve(s.devices)
    what = "evaluation" if s.policy == "shared" else "per-push training + evaluation"
    log(f"compiling {what} ({len(blocks)} blocks of {block_size} pushes"
        f"{f', sharded over {n_dev} devices' if n_dev > 1 else ''}) ...")
    pad = lambda lo, hi: (pad_rows(jax.tree.map(lambda x: x[lo:hi], cells), block_size),  # noqa: E731
                          pad_rows(cell_keys[lo:hi], block_size),
                          pad_rows(train_keys[lo:hi], block_size))
    eval_c, c = timed_compile(evaluate_block, *lead, *pad(*blocks[0]))
    compile_s += c
    steps_each = block_size * env.max_steps * (2 + (s.episodes if s.policy == "per-push" else 0))
    progress = Progress(log, "push block", len(blocks), steps_each)
    outcomes = []
    for b, (lo, hi) in enumerate(blocks):
        if ckpt.get(f"block_{b}"):
            like = jax.eval_shape(eval_c, *lead, *pad(lo, hi))
            outcomes.append(ckpt.restore(f"block_{b}", like))
            continue
        t0 = time.perf_counter()
        out = jax.block_until_ready(eval_c(*lead, *pad(lo, hi)))
        dt = time.perf_counter() - t0
        run_s += dt
        ckpt.save(f"block_{b}", out, **{f"block_{b}": True})
        progress.tick(dt, b)
        outcomes.append(out)

    def gather(k):
        parts = [jax.tree.map(lambda x, n=hi - lo: np.asarray(x)[:n], o[k])
                 for o, (lo, hi) in zip(outcomes, blocks, strict=True)]
        return jax.tree.map(lambda *xs: np.concatenate(xs), *parts)

    survived, nonfinite, contact = {}, {}, {}
    for k, name in enumerate(CONTROLLERS):
        out = gather(k)
        survived[name] = out.survived.reshape(len(dirs), len(imps))
        nonfinite[name] = int(out.nonfinite.sum())
        contact[name] = int(out.floor_contact.sum())
        log(f"evaluated {name}: {int(survived[name].sum())}/{n_cells} pushes survived")
    if s.policy == "per-push":
        train_episodes = int(gather(2).sum())
    ckpt.remove()

    env_steps = train_env_steps + 2 * n_cells * env.max_steps
    return SweepResult(directions_deg=dirs, impulses=imps, survived=survived,
                       nonfinite=nonfinite, floor_contact=contact, env_steps=int(env_steps),
                       physics_steps=int(env_steps * env.n_substeps), compile_s=compile_s,
                       run_s=run_s, train_episodes=train_episodes,
                       capture_bound=capture.lip_bound(env.mj_model, list(SOLE_GEOMS),
                                                       "trunk", dirs))
