"""The `nao` sweep: arms held still, the paper's ad-hoc controller and its DQN, over a
grid of horizontal pushes on the torso of the robot standing on its rounded soles.

The robot starts exactly balanced on the soles' thickest points (no start nudge), is
pushed at 0.2 s, and survives a cell when its torso stays within the fall angle for
`horizon` s. The DQN is trained first, with the paper's recipe and protocol (no pushes,
100 episodes, eps0 = 1), once per seed; its greedy target network (the paper's "final
network") is evaluated on every cell, and the table reports the median over seeds.
"""
from __future__ import annotations

import dataclasses
import os
import time
from collections.abc import Callable
from functools import partial

import jax
import jax.numpy as jnp
import numpy as np

from mjxbal import dqn_loop, envs
from mjxbal.agents import dqn
from mjxbal.agents.dqn import DQNConfig
from mjxbal.batching import sharded_vmap
from mjxbal.envs.base import PushParams
from mjxbal.experiments import nao_study, scripted
from mjxbal.sweep import grid
from mjxbal.sweep.work import Progress, pad_rows, split_blocks, timed_compile

CONTROLLERS = ("arms_still", "adhoc", "dqn")
LABELS = {"arms_still": "arms still", "adhoc": "ad-hoc (Algorithm 1)",
          "dqn": "DQN (median over seeds)"}
ADHOC_DT = 0.0516  # s: the ad-hoc controller's control period (300 actions in 15.7 s)


@dataclasses.dataclass(frozen=True)
class NaoSweepSettings:
    directions: int = 12
    resolution: float = 0.1      # N·s
    max_impulse: float = 3.0     # N·s
    horizon: float = 3.0         # s the robot must stay up
    seeds: int = 8               # DQN runs
    episodes: int = 100          # DQN training episodes per run (the paper's)
    train_steps: int = 6000      # control-step budget per run
    seed: int = 0
    chunk: int = 256
    devices: int = 0             # JAX devices to spread seeds and pushes over (0: all)


@dataclasses.dataclass
class NaoSweepResult:
    directions_deg: np.ndarray
    impulses: np.ndarray
    survived: dict[str, np.ndarray]   # controller -> (directions, impulses[, seeds])
    nonfinite: dict[str, int]
    train_episodes: np.ndarray        # per seed
    train_time_balanced: np.ndarray   # per seed: mean s per training episode
    env_steps: int
    physics_steps: int
    compile_s: float
    run_s: float


def run(settings: NaoSweepSettings, out_dir: str, resume: bool = False,
        log: Callable[[str], None] = print) -> NaoSweepResult:
    """Train the DQN runs, then evaluate the three controllers on every push cell, block
    by block; finished pieces are checkpointed under `out_dir/.checkpoint`."""
    from mjxbal.sweep.checkpoint import SweepCheckpoint

    s = settings
    dqn_env = envs.make("nao")                       # 86 ms control period, start nudge
    sweep_dqn_env = envs.make("nao", init_rate=0.0)
    adhoc_env = envs.make("nao", control_dt=ADHOC_DT, init_rate=0.0)
    config = DQNConfig()
    dirs = grid.directions(s.directions)
    imps = grid.impulses(s.resolution, s.max_impulse)
    cells = grid.push_cells(dirs, imps)
    n_cells = len(dirs) * len(imps)
    k_train, k_eval = jax.random.split(jax.random.PRNGKey(s.seed))
    ckpt = SweepCheckpoint(os.path.join(out_dir, ".checkpoint"),
                           dataclasses.asdict(s) | {"robot": "nao"}, resume)
    compile_s = run_s = 0.0

    # ---- DQN training: every seed in one vmapped program ----------------------------
    train = partial(dqn_loop.train_dqn, dqn_env, config, params=PushParams.make(),
                    num_steps=s.train_steps, max_episodes=s.episodes)
    seed_keys = jax.random.split(k_train, s.seeds)  # for the checkpoint's shapes only
    eps0 = jnp.ones(s.seeds, jnp.float32)
    if ckpt.get("trained"):
        like = jax.eval_shape(jax.vmap(train), seed_keys, eps0)
        like = jax.tree.map(lambda x: jnp.zeros(x.shape, x.dtype), like)
        runs = ckpt.restore("dqn", like)
        log("resumed: DQN runs already trained")
    else:
        log(f"training {s.seeds} DQN runs ({s.episodes} episodes each) ...")
        t0 = time.perf_counter()
        study = nao_study.StudySettings(seeds=s.seeds, episodes=s.episodes,
                                        max_steps=s.train_steps, devices=s.devices)
        hypers = jax.vmap(lambda e: dqn.hyper(config, e))(eps0)
        runs, seconds = nao_study.train_group(dqn_env, config, hypers, ["dqn"] * s.seeds,
                                              k_train, study, log, "DQN")
        run_s += seconds
        compile_s += time.perf_counter() - t0 - seconds
        ckpt.save("dqn", runs, trained=True)
    train_steps = int(np.asarray(runs.env_steps).sum())
    lengths = np.asarray(runs.episode_lengths, float)
    done = np.asarray(runs.episodes_done)
    balanced = np.array([lengths[i, :done[i]].mean() * dqn_env.config.control_dt
                         if done[i] else 0.0 for i in range(s.seeds)])
    log(f"trained: {done.min()}-{done.max()} episodes per run, mean time balanced "
        f"{balanced.mean():.2f} s per episode")

    # ---- evaluation -------------------------------------------------------------------
    adhoc_steps = round(s.horizon / ADHOC_DT)
    dqn_steps = round(s.horizon / dqn_env.config.control_dt)
    policy_params = runs.target_params

    def evaluate_cell(push, key):
        # both scripted controllers as one vmapped rollout: one copy of its physics
        # in the compiled program instead of two (the evaluation compiled ~1.5x longer)
        both = jax.vmap(lambda flag: scripted.rollout(adhoc_env, key, push, adhoc_steps,
                                                      "either", adhoc_flag=flag))(
            jnp.array([False, True]))
        still, adhoc = (jax.tree.map(lambda x, i=i: x[i], both) for i in (0, 1))
        greedy = jax.vmap(lambda p: dqn_loop.evaluate_greedy(
            sweep_dqn_env, config, p, key, push, dqn_steps))(policy_params)
        return {"arms_still": 1.0 - still.failed, "adhoc": 1.0 - adhoc.failed,
                "dqn": 1.0 - greedy.failed, "arms_still_nonfinite": still.nonfinite,
                "adhoc_nonfinite": adhoc.nonfinite, "dqn_nonfinite": greedy.nonfinite}

    blocks = split_blocks(n_cells, s.chunk)
    size = blocks[0][1] - blocks[0][0]
    cell_keys = jax.random.split(k_eval, n_cells)

    def evaluate_block(push, keys):
        return sharded_vmap(evaluate_cell, s.chunk, s.devices)(push, keys)

    take = lambda lo, hi: (pad_rows(jax.tree.map(lambda x: x[lo:hi], cells), size),
                           pad_rows(cell_keys[lo:hi], size))
    log(f"compiling the evaluation ({len(blocks)} blocks of {size} pushes) ...")
    block_c, c = timed_compile(evaluate_block, *take(*blocks[0]))
    compile_s += c
    first = ckpt.get("blocks_done", 0)
    outcomes = [ckpt.restore(f"block_{b}", jax.eval_shape(block_c, *take(*blocks[b])))
                for b in range(first)]
    if first:
        log(f"resumed after push block {first}/{len(blocks)}")
    steps_each = size * (2 * adhoc_steps + s.seeds * dqn_steps)
    progress = Progress(log, "push block", len(blocks), steps_each)
    for b in range(first, len(blocks)):
        t0 = time.perf_counter()
        out = jax.block_until_ready(block_c(*take(*blocks[b])))
        dt = time.perf_counter() - t0
        run_s += dt
        ckpt.save(f"block_{b}", out, blocks_done=b + 1)
        outcomes.append(out)
        progress.tick(dt, b)

    def gather(name):
        return np.concatenate([np.asarray(o[name])[:hi - lo]
                               for o, (lo, hi) in zip(outcomes, blocks, strict=True)])

    survived = {name: gather(name) for name in CONTROLLERS}
    survived = {n: x.reshape((len(dirs), len(imps)) + x.shape[1:]) for n, x in survived.items()}
    nonfinite = {name: int(gather(f"{name}_nonfinite").sum()) for name in CONTROLLERS}
    eval_steps = n_cells * (2 * adhoc_steps + s.seeds * dqn_steps)
    physics = (train_steps * dqn_env.n_substeps
               + n_cells * (2 * adhoc_steps * adhoc_env.n_substeps
                            + s.seeds * dqn_steps * dqn_env.n_substeps))
    return NaoSweepResult(
        directions_deg=dirs, impulses=imps, survived=survived,
        nonfinite=nonfinite, train_episodes=done, train_time_balanced=balanced,
        env_steps=train_steps + eval_steps, physics_steps=physics, compile_s=compile_s,
        run_s=run_s)


def ranges(result: NaoSweepResult) -> dict[str, np.ndarray]:
    """Largest impulse survived per direction: arms still, ad-hoc, the DQN's median over
    seeds and its best seed."""
    out = {c: grid.largest_survived(result.survived[c], result.impulses)
           for c in ("arms_still", "adhoc")}
    per_seed = np.stack([grid.largest_survived(result.survived["dqn"][..., i], result.impulses)
                         for i in range(result.survived["dqn"].shape[-1])], axis=1)
    out["dqn"] = np.median(per_seed, axis=1)
    out["dqn_best"] = per_seed.max(axis=1)
    out["dqn_per_seed"] = per_seed
    return out
