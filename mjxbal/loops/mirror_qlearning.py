"""Q-learning of several independent learners at once, each with its own mirror-
symmetric table (`agents.mirror_q`) and a group of envs acting on it, as one program.

The learners' tables are stacked (learners, states, actions) and updated as one table
whose rows are offset per learner, so K learners cost K times one learner's data and
no more programs. Same segment structure and totals as `loops.qlearning`."""
from __future__ import annotations

from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
from flax import struct

from mjxbal.agents import mirror_q, qlearning
from mjxbal.agents.discretise import Discretiser
from mjxbal.agents.mirror_q import Mirror
from mjxbal.agents.qlearning import QLearningConfig
from mjxbal.batching import DEFAULT_CHUNK, on_every_device, sharded_vmap
from mjxbal.envs.contract import Env
from mjxbal.loops.autoreset import auto_reset
from mjxbal.loops.qlearning import TaskFn, TrainStats, tally
from mjxbal.loops.rollout import Policy, memoryless


@struct.dataclass
class GroupCarry:
    """The learners' tables and visit counts (learners, states, actions), every env's
    state, task and running return, and the totals."""

    q: jax.Array
    visits: jax.Array
    state: Any
    task: Any
    ret: jax.Array
    stats: TrainStats


def group_init(env: Env, disc: Discretiser, key: jax.Array, task_fn: TaskFn,
               learners: int, envs_each: int, q_init: float = 0.0) -> GroupCarry:
    """`learners` tables filled with `q_init`, `envs_each` envs per learner at their
    reset state with fresh tasks (env e acts for learner e // envs_each)."""
    n = learners * envs_each
    k_init, k_task = jax.random.split(key)
    task = jax.vmap(task_fn)(jax.random.split(k_task, n))
    start = jax.vmap(env.reset)(jax.random.split(k_init, n), task)
    shape = (learners, disc.num_states, env.num_actions)
    zero = jnp.zeros((), jnp.float32)
    return GroupCarry(q=jnp.full(shape, q_init, jnp.float32), visits=jnp.zeros(shape),
                      state=start, task=task, ret=jnp.zeros(n, jnp.float32),
                      stats=TrainStats(zero, zero, zero, zero))


def _learn(disc: Discretiser, mirror: Mirror, config: QLearningConfig, learner: jax.Array):
    def learn(q, visits, stats, ret, obs, a, reward, next_obs, terminal, ended):
        k, s, n_act = q.shape
        offset = learner * s
        flat_q, flat_v = mirror_q.update(q.reshape(k * s, n_act), visits.reshape(k * s, n_act),
                                         disc, mirror, obs, a, reward, next_obs, terminal,
                                         config, offset=offset)
        stats, ret = tally(stats, ret, reward, terminal, ended)
        return flat_q.reshape(q.shape), flat_v.reshape(q.shape), stats, ret
    return learn


def group_segment(env: Env, disc: Discretiser, mirror: Mirror, config: QLearningConfig,
                  carry: GroupCarry, key: jax.Array, task_fn: TaskFn, num_steps: int,
                  chunk_size: int = DEFAULT_CHUNK, devices: int = 0) -> GroupCarry:
    """`num_steps` control steps of every learner's envs; an ended episode restarts at
    once (`auto_reset`) with a new task. The physics is spread over `devices`;
    the table update sees every env's transition, in env order, on every device."""
    learners = carry.q.shape[0]
    n = carry.ret.shape[0]
    learner = jnp.asarray(np.arange(n) // (n // learners), jnp.int32)
    step_all = sharded_vmap(env.step, chunk_size, devices)
    learn = on_every_device(_learn(disc, mirror, config, learner), devices)

    def body(c: GroupCarry, key):
        k_act, k_new = jax.random.split(key)
        row, flipped, own = mirror_q.canonical(disc, mirror, c.state.obs)
        values = c.q[learner, row]
        best = mirror_q.choose(values, jnp.zeros_like(values), flipped, own, mirror)
        a = jax.vmap(qlearning.explore, in_axes=(0, None, 0, None))(
            best, env.num_actions, jax.random.split(k_act, n), config.epsilon)
        nxt = step_all(c.state, a, c.task)
        ended = nxt.done > 0
        q, visits, stats, ret = learn(c.q, c.visits, c.stats, c.ret, c.state.obs, a,
                                      nxt.reward, nxt.obs, nxt.failed, ended)
        new_task = jax.vmap(task_fn)(jax.random.split(k_new, n))
        reset_keys = jax.random.split(jax.random.fold_in(k_new, 1), n)
        state, task = jax.vmap(lambda s, k, t, m: auto_reset(env, s, k, t, m))(
            nxt, reset_keys, c.task, new_task)
        return GroupCarry(q=q, visits=visits, state=state, task=task, ret=ret,
                          stats=stats), None

    carry, _ = jax.lax.scan(body, carry, jax.random.split(key, num_steps))
    return carry


def greedy_policy(q: jax.Array, visits: jax.Array, disc: Discretiser, mirror: Mirror,
                  min_visits: jax.Array | float = 0.0) -> Policy:
    """One learner's deployed policy: greedy in its symmetric table under SPIBB."""
    return memoryless(lambda obs: mirror_q.greedy(q, visits, disc, mirror, obs, min_visits))
