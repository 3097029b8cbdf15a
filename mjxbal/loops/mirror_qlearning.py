"""Q-learning of several independent learners at once, each with its own mirror-
symmetric table (`agents.mirror_q`) and a group of envs acting on it, as one program.

The learners' tables are stacked (learners, states, actions) and updated as one table
whose rows are offset per learner, so K learners cost K times one learner's data and
no more programs. Same segment structure and totals as `loops.qlearning`.

Each learner's training tasks come from a sampler the carry holds (`TaskSampler`: it
draws a task for a learner and is told how each episode ended, so it may follow the
learner, e.g. `envs.push_curriculum`; `Drawn` wraps a plain key -> task function), and
each learner has its own step rule (`sequential`, see `qlearning.averaged_add`)."""
from __future__ import annotations

from typing import Any, Protocol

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


class TaskSampler(Protocol):
    """Draws each learner's training tasks, and may follow how its episodes end."""

    def draw(self, key: jax.Array, learner: jax.Array) -> Any: ...

    def observe(self, task: Any, learner: jax.Array, ended: jax.Array,
                failed: jax.Array) -> "TaskSampler": ...


@struct.dataclass
class Drawn:
    """A sampler that draws every task from `fn(key)`, whoever learns and whatever
    happened."""

    fn: TaskFn = struct.field(pytree_node=False)

    def draw(self, key: jax.Array, learner: jax.Array) -> Any:
        del learner
        return self.fn(key)

    def observe(self, task: Any, learner: jax.Array, ended: jax.Array,
                failed: jax.Array) -> "Drawn":
        return self


@struct.dataclass
class GroupCarry:
    """The learners' tables and visit counts (learners, states, actions), their step
    rules (`sequential` (learners,)), the task sampler, every env's state, task and
    running return, and the totals."""

    q: jax.Array
    visits: jax.Array
    sequential: jax.Array
    sampler: Any
    state: Any
    task: Any
    ret: jax.Array
    stats: TrainStats


def learner_of(carry: GroupCarry) -> jax.Array:
    """The learner each env acts for (envs,): env e for learner e // envs_each."""
    n, learners = carry.ret.shape[0], carry.q.shape[0]
    return jnp.asarray(np.arange(n) // (n // learners), jnp.int32)


def _draw(sampler: TaskSampler, key: jax.Array, learner: jax.Array) -> Any:
    return jax.vmap(sampler.draw)(jax.random.split(key, learner.shape[0]), learner)


def group_init(env: Env, disc: Discretiser, key: jax.Array, sampler: TaskSampler | TaskFn,
               learners: int, envs_each: int, q_init: float = 0.0,
               sequential: jax.Array | bool = False) -> GroupCarry:
    """`learners` tables filled with `q_init`, `envs_each` envs per learner at their
    reset state with fresh tasks from `sampler` (a plain key -> task function is
    wrapped in `Drawn`); `sequential` the learners' step rules (one, or (learners,))."""
    sampler = sampler if hasattr(sampler, "observe") else Drawn(sampler)
    n = learners * envs_each
    learner = jnp.asarray(np.arange(n) // envs_each, jnp.int32)
    k_init, k_task = jax.random.split(key)
    task = _draw(sampler, k_task, learner)
    start = jax.vmap(env.reset)(jax.random.split(k_init, n), task)
    shape = (learners, disc.num_states, env.num_actions)
    zero = jnp.zeros((), jnp.float32)
    return GroupCarry(q=jnp.full(shape, q_init, jnp.float32), visits=jnp.zeros(shape),
                      sequential=jnp.broadcast_to(jnp.asarray(sequential, bool), (learners,)),
                      sampler=sampler, state=start, task=task,
                      ret=jnp.zeros(n, jnp.float32), stats=TrainStats(zero, zero, zero, zero))


def _learn(disc: Discretiser, mirror: Mirror, config: QLearningConfig, learner: jax.Array):
    def learn(q, visits, sequential, stats, ret, obs, a, reward, next_obs, terminal, ended):
        k, s, n_act = q.shape
        offset = learner * s
        flat_q, flat_v = mirror_q.update(q.reshape(k * s, n_act), visits.reshape(k * s, n_act),
                                         disc, mirror, obs, a, reward, next_obs, terminal,
                                         config, offset=offset,
                                         sequential=sequential[learner])
        stats, ret = tally(stats, ret, reward, terminal, ended)
        return flat_q.reshape(q.shape), flat_v.reshape(q.shape), stats, ret
    return learn


def group_segment(env: Env, disc: Discretiser, mirror: Mirror, config: QLearningConfig,
                  carry: GroupCarry, key: jax.Array, num_steps: int,
                  chunk_size: int = DEFAULT_CHUNK, devices: int = 0,
                  epsilon: jax.Array | None = None) -> GroupCarry:
    """`num_steps` control steps of every learner's envs; an ended episode restarts at
    once (`auto_reset`) with a new task from the carry's sampler, which is first told
    how it ended. `epsilon` (learners,) gives each learner its own exploration rate
    (default: `config.epsilon` for all). The physics is spread over `devices`; the
    table update sees every env's transition, in env order, on every device."""
    n = carry.ret.shape[0]
    learner = learner_of(carry)
    eps = jnp.broadcast_to(config.epsilon if epsilon is None else epsilon[learner], (n,))
    step_all = sharded_vmap(env.step, chunk_size, devices)
    learn = on_every_device(_learn(disc, mirror, config, learner), devices)

    def body(c: GroupCarry, key):
        k_act, k_new = jax.random.split(key)
        row, flipped, own = mirror_q.canonical(disc, mirror, c.state.obs)
        values = c.q[learner, row]
        best = mirror_q.choose(values, jnp.zeros_like(values), flipped, own, mirror)
        a = jax.vmap(qlearning.explore, in_axes=(0, None, 0, 0))(
            best, env.num_actions, jax.random.split(k_act, n), eps)
        nxt = step_all(c.state, a, c.task)
        ended = nxt.done > 0
        q, visits, stats, ret = learn(c.q, c.visits, c.sequential, c.stats, c.ret,
                                      c.state.obs, a, nxt.reward, nxt.obs, nxt.failed, ended)
        sampler = c.sampler.observe(c.task, learner, ended, nxt.failed > 0)
        new_task = _draw(sampler, k_new, learner)
        reset_keys = jax.random.split(jax.random.fold_in(k_new, 1), n)
        state, task = jax.vmap(lambda s, k, t, m: auto_reset(env, s, k, t, m))(
            nxt, reset_keys, c.task, new_task)
        return c.replace(q=q, visits=visits, sampler=sampler, state=state, task=task,
                         ret=ret, stats=stats), None

    carry, _ = jax.lax.scan(body, carry, jax.random.split(key, num_steps))
    return carry


def greedy_policy(q: jax.Array, visits: jax.Array, disc: Discretiser, mirror: Mirror,
                  min_visits: jax.Array | float = 0.0) -> Policy:
    """One learner's deployed policy: greedy in its symmetric table under SPIBB."""
    return memoryless(lambda obs: mirror_q.greedy(q, visits, disc, mirror, obs, min_visits))
