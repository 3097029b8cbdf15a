"""A whole DQN training run on one env as a single `lax.scan`, in resumable segments,
for one run or a sharded group of runs, and the greedy rollout of a trained net.

The env is any `envs.contract.Env` with discrete actions; `task` is its per-episode
task (the same every episode of a run); `params` are always network weights.
An ended episode restarts inside the scan from a fresh reset state (`autoreset`). Once
`max_episodes` episodes have ended the run freezes (every later step is a masked
no-op; only the replay memory, never read again, is left unmasked), so that runs
vmapped over seeds and `eps0` each see exactly `max_episodes` episodes although their
episodes differ in length. Close over or mark static `env`, `config`,
`num_steps`, `max_episodes` and `snapshot_steps` to jit; vmap over `key` and `eps0`:

    train = lambda key, eps0: train_dqn(env, config, key, None, num_steps=5000,
                                        max_episodes=300, eps0=eps0)
    runs = jax.jit(jax.vmap(train))(jax.random.split(key, 4), jnp.array([1., 1., .5, .5]))
"""
from __future__ import annotations

import functools
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
from flax import struct

from mjxbal.agents import dqn
from mjxbal.agents.dqn import DQNConfig, DQNState
from mjxbal.batching import sharded_vmap, tree_where
from mjxbal.envs.contract import Env
from mjxbal.loops.autoreset import auto_reset
from mjxbal.loops.progress import ProgressFn, floats, refuse_traced, segments
from mjxbal.loops.rollout import Policy, Trace, memoryless, rollout


@struct.dataclass
class DQNRun:
    """What a training run returns.

    `episode_lengths` (control steps) and `episode_failed` have shape (max_episodes,);
    entries past `episodes_done` are 0. `snapshots` are the online params (leading axis
    len(snapshot_steps)) right after each of `snapshot_steps` total env steps; where
    `snapshot_reached` is False the run ended before that step and the entry holds
    the final params. `last_loss` is the loss of the last gradient step (NaN if none).
    """

    online_params: Any
    target_params: Any
    episode_lengths: jax.Array
    episode_failed: jax.Array
    episodes_done: jax.Array
    env_steps: jax.Array
    updates: jax.Array
    last_loss: jax.Array
    snapshots: Any
    snapshot_reached: jax.Array
    snapshot_steps: tuple[int, ...] = struct.field(pytree_node=False, default=())


SNAPSHOT_STEPS = (500, 1000, 1500, 2000)  # the paper's Figure 8


@struct.dataclass
class TrainCarry:
    """A training run in progress (a pytree: checkpoint it, resume it)."""

    env_state: Any
    agent: DQNState
    loop_key: jax.Array
    tick: jax.Array  # scan steps taken, frozen or not (int32): the step's key index
    env_steps: jax.Array
    episodes_done: jax.Array
    lengths: jax.Array
    failed: jax.Array
    snapshots: Any
    last_loss: jax.Array


def _train_step(env: Env, config: DQNConfig, task: Any, snap_at: jax.Array,
                max_episodes: int, c: TrainCarry, key: jax.Array) -> TrainCarry:
    """One control step: act, step the env, learn, record, restart the episode if it
    ended."""
    k_act, k_reset = jax.random.split(key)
    obs = c.env_state.obs
    action = dqn.act(config, c.agent, obs, k_act)
    nxt = env.step(c.env_state, action, task)
    terminal = nxt.done if config.terminal_on_timeout else nxt.failed
    agent, loss = dqn.update(config, c.agent, obs, action, nxt.reward, nxt.obs,
                             terminal, nxt.done)
    done = nxt.done > 0
    env_steps = c.env_steps + 1

    ep = jnp.minimum(c.episodes_done, max_episodes - 1)
    lengths = c.lengths.at[ep].set(jnp.where(done, nxt.step, c.lengths[ep]))
    failed = c.failed.at[ep].set(jnp.where(done, nxt.failed, c.failed[ep]))

    hit = snap_at == env_steps

    def snap(old, new):
        return jnp.where(hit.reshape(hit.shape + (1,) * new.ndim), new[None], old)

    snapshots = jax.tree.map(snap, c.snapshots, agent.params)
    env_state, _ = auto_reset(env, nxt, k_reset, task)
    last_loss = jnp.where(agent.updates > c.agent.updates, loss, c.last_loss)
    return c.replace(env_state=env_state, agent=agent, env_steps=env_steps,
                     episodes_done=c.episodes_done + done.astype(jnp.int32),
                     lengths=lengths, failed=failed, snapshots=snapshots,
                     last_loss=last_loss)


def train_start(env: Env, config: DQNConfig, key: jax.Array, task: Any, max_episodes: int,
                eps0: Any = 1.0, snapshot_steps: tuple[int, ...] = SNAPSHOT_STEPS) -> TrainCarry:
    """A fresh learner at the start of its first episode. `eps0` is a `dqn.Hyper` or
    the exploration rate of episode 0 (every other hyperparameter from `config`)."""
    k_env, k_agent, k_loop = jax.random.split(key, 3)
    agent = dqn.init(config, env.observation_size, env.num_actions, k_agent, eps0)
    num_snaps = len(snapshot_steps)
    zero = jnp.zeros((), jnp.int32)
    return TrainCarry(
        env_state=env.reset(k_env, task), agent=agent, loop_key=k_loop, tick=zero,
        env_steps=zero, episodes_done=zero,
        lengths=jnp.zeros(max_episodes, jnp.int32),
        failed=jnp.zeros(max_episodes, jnp.float32),
        snapshots=jax.tree.map(lambda p: jnp.broadcast_to(p, (num_snaps,) + p.shape),
                               agent.params),
        last_loss=jnp.full((), jnp.nan, jnp.float32))


def train_segment(env: Env, config: DQNConfig, carry: TrainCarry, task: Any, num_steps: int,
                  max_episodes: int, snapshot_steps: tuple[int, ...] = SNAPSHOT_STEPS) -> TrainCarry:
    """`num_steps` more control steps (masked no-ops once `max_episodes` episodes have
    ended). Step t draws its randomness from `fold_in(loop_key, t)`, so a run split into
    segments of any length gives the same result as one long scan."""
    snap_at = jnp.asarray(snapshot_steps, jnp.int32).reshape(-1)

    def body(c: TrainCarry, _: None) -> tuple[TrainCarry, None]:
        k = jax.random.fold_in(c.loop_key, c.tick)
        # Freeze by selection once max_episodes have ended. The replay memory is exempt
        # (nothing reads it after that): under vmap a cond or select over it would copy
        # the whole memory every step.
        new = _train_step(env, config, task, snap_at, max_episodes, c, k)
        out = tree_where(c.episodes_done < max_episodes, new, c)
        out = out.replace(agent=out.agent.replace(buffer=new.agent.buffer), tick=c.tick + 1)
        return out, None

    return jax.lax.scan(body, carry, None, length=num_steps)[0]


def train_result(carry: TrainCarry, snapshot_steps: tuple[int, ...] = SNAPSHOT_STEPS) -> DQNRun:
    """The `DQNRun` of a (possibly unfinished) training carry."""
    c = carry
    snap_at = jnp.asarray(snapshot_steps, jnp.int32).reshape(-1)
    reached = snap_at <= c.env_steps
    snapshots = jax.tree.map(
        lambda s, p: jnp.where(reached.reshape(reached.shape + (1,) * p.ndim), s, p[None]),
        c.snapshots, c.agent.params)
    return DQNRun(online_params=c.agent.params, target_params=c.agent.target_params,
                  episode_lengths=c.lengths, episode_failed=c.failed,
                  episodes_done=c.episodes_done, env_steps=c.env_steps,
                  updates=c.agent.updates, last_loss=c.last_loss, snapshots=snapshots,
                  snapshot_reached=reached, snapshot_steps=tuple(snapshot_steps))


def train_dqn(env: Env, config: DQNConfig, key: jax.Array, task: Any, num_steps: int,
              max_episodes: int, eps0: Any = 1.0,
              snapshot_steps: tuple[int, ...] = SNAPSHOT_STEPS,
              progress_fn: ProgressFn | None = None,
              progress_every: int | None = None) -> DQNRun:
    """Train a fresh DQN on `env` (with `task`, the same every episode; None: the env's
    default) for `num_steps` control steps or until `max_episodes` episodes have ended,
    whichever comes first; later steps are masked no-ops. Jittable with everything but
    `key`, `task` and `eps0` static; vmappable over `key` and `eps0` (a number or a
    `dqn.Hyper`). The same as `train_start`, then `train_segment`s, then `train_result`.
    With `progress_fn(step, metrics)` (brax's hook; metrics from `summary`) call it
    outside jit: it jits segments of `progress_every` control steps (default a tenth)
    and reports after each, the same run bit for bit (steps draw keys by index)."""
    carry_of = functools.partial(train_start, env, config, max_episodes=max_episodes,
                                 snapshot_steps=snapshot_steps)
    segment = functools.partial(train_segment, env, config, max_episodes=max_episodes,
                                snapshot_steps=snapshot_steps)
    if progress_fn is None:
        carry = carry_of(key, task, eps0=eps0)
        carry = segment(carry, task, num_steps=num_steps)
        return train_result(carry, snapshot_steps)
    refuse_traced((key, eps0), "train_dqn")
    ranges = list(segments(num_steps, progress_every))
    carry = jax.jit(lambda k, t, e: carry_of(k, t, eps0=e))(key, task, eps0)
    runs = {}
    for start, stop in ranges:
        if stop - start not in runs:    # one compile per segment length
            runs[stop - start] = jax.jit(functools.partial(segment, num_steps=stop - start))
        carry = runs[stop - start](carry, task)
        progress_fn(stop, floats(summary(carry)))
    return train_result(carry, snapshot_steps)


def summary(carry: TrainCarry) -> dict[str, jax.Array]:
    """A run's totals as the progress hook reports them: env steps, episodes ended, the
    failure rate and mean length of those episodes (NaN before the first), the last loss."""
    done = carry.episodes_done
    ended = jnp.arange(carry.lengths.shape[0]) < done
    count = jnp.where(done > 0, done, jnp.nan)
    return {"env_steps": carry.env_steps, "episodes": done,
            "failure_rate": jnp.where(ended, carry.failed, 0.0).sum() / count,
            "mean_length": jnp.where(ended, carry.lengths, 0).sum() / count,
            "loss": carry.last_loss}


def greedy_policy(config: DQNConfig, params: Any) -> Policy:
    """argmax_a Q(obs, a) of the net with weights `params`."""
    return memoryless(lambda obs: dqn.greedy(config, params, obs))


def greedy_rollout(env: Env, config: DQNConfig, params: Any, key: jax.Array, task: Any,
                   num_steps: int, keep_steps: bool = True) -> Trace:
    """The greedy policy of the net `params` for `num_steps` control steps from
    `env.reset(key, task)` (see `rollout.rollout`)."""
    return rollout(env, greedy_policy(config, params), key, task, num_steps, keep_steps)


# ---- groups of runs: one sharded, vmapped program, run in segments ---------------------
def group_start(env: Env, config: DQNConfig, task: Any, max_episodes: int, rows: int,
                devices: int = 0, snapshot_steps: tuple[int, ...] = SNAPSHOT_STEPS) -> Any:
    """A function (keys (rows,), hypers: a batched `dqn.Hyper`) -> the batched carry of
    `rows` fresh runs, spread over `devices` JAX devices (0: all)."""
    def one(key: jax.Array, hyper: Any) -> TrainCarry:
        return train_start(env, config, key, task, max_episodes, hyper, snapshot_steps)

    return sharded_vmap(one, rows, devices)


def group_segment(env: Env, config: DQNConfig, task: Any, num_steps: int, max_episodes: int,
                  rows: int, devices: int = 0,
                  snapshot_steps: tuple[int, ...] = SNAPSHOT_STEPS) -> Any:
    """A function batched carry -> the carry `num_steps` control steps later, every run
    of the group at once (runs that have their episodes stay frozen)."""
    one = functools.partial(train_segment, env, config, task=task, num_steps=num_steps,
                            max_episodes=max_episodes, snapshot_steps=snapshot_steps)
    return sharded_vmap(one, rows, devices)


def group_finished(carry: TrainCarry, max_episodes: int) -> bool:
    """Whether every run of a batched carry has ended `max_episodes` episodes."""
    return bool(np.asarray(carry.episodes_done).min() >= max_episodes)


def group_result(carry: TrainCarry, snapshot_steps: tuple[int, ...] = SNAPSHOT_STEPS) -> DQNRun:
    """`train_result` of every run of a batched carry."""
    return jax.vmap(functools.partial(train_result, snapshot_steps=snapshot_steps))(carry)
