"""Tabular Q-learning on an env (`envs.contract.Env` with discrete actions): many envs
acting on one shared Q-table, and the table's greedy evaluation through `rollout`.

Episode ends are handled inside `lax.scan` by `autoreset.auto_reset` (a fresh episode
with a new task), so a whole training run is one XLA program; `train_init` /
`train_segment` run it in pieces.
"""
from __future__ import annotations

from typing import Any, Callable

import jax
import jax.numpy as jnp
from flax import struct

from mjxbal.agents import qlearning
from mjxbal.agents.discretise import Discretiser
from mjxbal.agents.qlearning import QLearningConfig
from mjxbal.batching import DEFAULT_CHUNK, on_every_device, sharded_vmap
from mjxbal.envs.contract import Env, Mirrored
from mjxbal.loops.autoreset import auto_reset
from mjxbal.loops.progress import ProgressFn, floats, refuse_traced, segments
from mjxbal.loops.rollout import Policy, Trace, constant, either, memoryless, rollout

TaskFn = Callable[[jax.Array], Any]  # key -> a fresh episode's task


@struct.dataclass
class TrainStats:
    """Totals of a training run: episodes ended, of which failed, and env steps."""

    episodes: jax.Array
    failures: jax.Array
    env_steps: jax.Array
    return_sum: jax.Array  # summed return of the episodes that ended


@struct.dataclass
class TrainCarry:
    """Everything a training run carries from one segment to the next: the Q-table,
    each env's state, task and running return, and the totals.
    It is a pytree of arrays, so it can be checkpointed and resumed."""

    q: jax.Array
    state: Any
    task: Any
    ret: jax.Array
    stats: TrainStats


def tally(stats: TrainStats, ret: jax.Array, reward: jax.Array, terminal: jax.Array,
          ended: jax.Array) -> tuple[TrainStats, jax.Array]:
    """The totals after one step of every env (all (envs,)), and each env's running
    return (reset to 0 where its episode ended)."""
    ret = ret + reward
    endf = ended.astype(jnp.float32)
    stats = TrainStats(episodes=stats.episodes + endf.sum(),
                       failures=stats.failures + (endf * terminal).sum(),
                       env_steps=stats.env_steps + ret.shape[0],
                       return_sum=stats.return_sum + (endf * ret).sum())
    return stats, jnp.where(ended, 0.0, ret)


def train_init(env: Env, disc: Discretiser, key: jax.Array, task_fn: TaskFn,
               num_envs: int, q: jax.Array | None = None, q_init: float = 0.0) -> TrainCarry:
    """`num_envs` envs at their reset state with fresh tasks, and a Q-table
    (`q`, or a new one filled with `q_init`; see `qlearning.init`)."""
    if q is None:
        q = qlearning.init(disc.num_states, env.num_actions, q_init)
    k_init, k_task = jax.random.split(key)
    task = jax.vmap(task_fn)(jax.random.split(k_task, num_envs))
    start = jax.vmap(env.reset)(jax.random.split(k_init, num_envs), task)
    zero = jnp.zeros((), jnp.float32)
    return TrainCarry(q=q, state=start, task=task,
                      ret=jnp.zeros(num_envs, jnp.float32),
                      stats=TrainStats(zero, zero, zero, zero))


def train_segment(env: Env, disc: Discretiser, config: QLearningConfig, carry: TrainCarry,
                  key: jax.Array, task_fn: TaskFn, num_steps: int,
                  chunk_size: int = DEFAULT_CHUNK, mirror: bool = True,
                  devices: int = 0) -> TrainCarry:
    """`num_steps` control steps of Q-learning for every env of `carry`, all acting on
    one shared Q-table. An ended episode restarts at once (`auto_reset`) with a new
    task from `task_fn(key)`. With `mirror` and an env that is `Mirrored` (a
    symmetry of the robot), every transition also updates the table as its mirror image.
    The env steps are spread over `devices` JAX devices (0: all); the table update sees
    every env's transition, in env order."""
    return train_steps(env, disc, config, carry, jax.random.split(key, num_steps), task_fn,
                       chunk_size, mirror, devices)


def train_steps(env: Env, disc: Discretiser, config: QLearningConfig, carry: TrainCarry,
                step_keys: jax.Array, task_fn: TaskFn, chunk_size: int = DEFAULT_CHUNK,
                mirror: bool = True, devices: int = 0) -> TrainCarry:
    """`train_segment` with its per-step keys given (one per control step): any split
    of a run's keys into consecutive pieces gives the run of the whole."""
    num_envs = carry.ret.shape[0]
    step_all = sharded_vmap(env.step, chunk_size, devices)
    use_mirror = mirror and isinstance(env, Mirrored)

    def learn(q, stats, ret, obs, a, reward, next_obs, terminal, ended):
        """The table update and the totals, from every env's transition in env order."""
        s, s2 = disc(obs), disc(next_obs)
        if use_mirror:
            obs_m, a_m = jax.vmap(env.mirror)(obs, a)
            next_m, _ = jax.vmap(env.mirror)(next_obs, a)
            cat = lambda x, y: jnp.concatenate([x, y])  # noqa: E731
            q = qlearning.update(q, cat(s, disc(obs_m)), cat(a, a_m), cat(reward, reward),
                                 cat(s2, disc(next_m)), cat(terminal, terminal), config)
        else:
            q = qlearning.update(q, s, a, reward, s2, terminal, config)
        stats, ret = tally(stats, ret, reward, terminal, ended)
        return q, stats, ret

    learn_everywhere = on_every_device(learn, devices)

    def body(c: TrainCarry, key):
        k_act, k_new = jax.random.split(key)
        # The physics is spread over the devices; the table update and the totals are
        # computed whole on every device from all the transitions (`on_every_device`
        # gathers them), so that they are the one-device numbers whatever the count.
        a = jax.vmap(qlearning.act, in_axes=(None, 0, 0, None))(
            c.q, disc(c.state.obs), jax.random.split(k_act, num_envs), config.epsilon)
        nxt = step_all(c.state, a, c.task)
        ended = nxt.done > 0
        q, stats, ret = learn_everywhere(c.q, c.stats, c.ret, c.state.obs, a, nxt.reward,
                                         nxt.obs, nxt.failed, ended)
        new_task = jax.vmap(task_fn)(jax.random.split(k_new, num_envs))
        reset_keys = jax.random.split(jax.random.fold_in(k_new, 1), num_envs)
        state, task = jax.vmap(lambda s, k, t, n: auto_reset(env, s, k, t, n))(
            nxt, reset_keys, c.task, new_task)
        return TrainCarry(q=q, state=state, task=task, ret=ret, stats=stats), None

    carry, _ = jax.lax.scan(body, carry, step_keys)
    return carry


def summary(stats: TrainStats) -> dict[str, jax.Array]:
    """A run's totals as the progress hook reports them (`failure_rate` and
    `mean_return` over the episodes ended so far; NaN before the first)."""
    ended = jnp.where(stats.episodes > 0, stats.episodes, jnp.nan)
    return {"env_steps": stats.env_steps, "episodes": stats.episodes,
            "failure_rate": stats.failures / ended, "mean_return": stats.return_sum / ended}


def train_q(env: Env, disc: Discretiser, config: QLearningConfig, key: jax.Array,
            task_fn: TaskFn, num_envs: int, num_steps: int,
            q: jax.Array | None = None, chunk_size: int = DEFAULT_CHUNK,
            mirror: bool = True, q_init: float = 0.0, devices: int = 0,
            progress_fn: ProgressFn | None = None,
            progress_every: int | None = None) -> tuple[jax.Array, TrainStats]:
    """Q-learning with `num_envs` envs acting in parallel on one shared Q-table for
    `num_steps` control steps each (`train_init` then one `train_segment`).

    Returns the Q-table and run totals. Jit it with `env`, `disc`, `task_fn`,
    `num_envs`, `num_steps` and `chunk_size` static (close over them). With
    `progress_fn(step, metrics)` (brax's hook; metrics from `summary`) call it outside
    jit instead: it jits its own segments of `progress_every` control steps (default a
    tenth) and reports after each; the result is the same run's, bit for bit.
    """
    k_init, k_loop = jax.random.split(key)
    if progress_fn is None:
        carry = train_init(env, disc, k_init, task_fn, num_envs, q, q_init)
        carry = train_segment(env, disc, config, carry, k_loop, task_fn, num_steps,
                              chunk_size, mirror, devices)
        return carry.q, carry.stats
    refuse_traced(key, "train_q")
    ranges = list(segments(num_steps, progress_every))  # checks the period first
    carry = jax.jit(lambda k, q0: train_init(env, disc, k, task_fn, num_envs, q0, q_init))(
        k_init, q)
    run = jax.jit(lambda c, ks: train_steps(env, disc, config, c, ks, task_fn, chunk_size,
                                            mirror, devices))
    step_keys = jax.random.split(k_loop, num_steps)
    for start, stop in ranges:
        carry = run(carry, step_keys[start:stop])
        progress_fn(stop, floats(summary(carry.stats)))
    return carry.q, carry.stats


def greedy_policy(q: jax.Array, disc: Discretiser) -> Policy:
    """The greedy action of `q` in the observation's cell."""
    return memoryless(lambda obs: qlearning.greedy(q, disc(obs)))


def table_or_baseline(q: jax.Array, disc: Discretiser, use_q: jax.Array) -> Policy:
    """Greedy in `q` where the traced `use_q` holds, else action 0 (the env's "do
    nothing", e.g. arms held): the baseline and the learned policy in one program."""
    return either(use_q, greedy_policy(q, disc), constant(0))


def evaluate(env: Env, disc: Discretiser, q: jax.Array, use_q: jax.Array, key: jax.Array,
             tasks: Any, q_per_row: bool = False,
             chunk_size: int = DEFAULT_CHUNK, devices: int = 0) -> Trace:
    """One `env.max_steps` episode of `table_or_baseline` for every row of the batched
    `tasks`, spread over `devices` JAX devices (0: all), `chunk_size` rows at a time on
    each. With `q_per_row`, `q` is (rows, states, actions): one table per row."""
    n = jax.tree.leaves(tasks)[0].shape[0]
    keys = jax.random.split(key, n)

    def run(qq, task, k):
        return rollout(env, table_or_baseline(qq, disc, use_q), k, task, env.max_steps)

    if q_per_row:
        return sharded_vmap(run, chunk_size, devices)(q, tasks, keys)
    return sharded_vmap(lambda t, k: run(q, t, k), chunk_size, devices)(tasks, keys)
