"""Jittable training and evaluation loops that wire an env to a tabular agent.

An env is anything with `reset(key, params) -> State`, `step(state, action, params)
-> State`, `num_actions`, and `State.obs/reward/done/failed`; the loops never look
inside it. Episode ends are handled inside `lax.scan` by restoring a start state, so a
whole training run is one XLA program.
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

ParamsFn = Callable[[jax.Array], Any]


@struct.dataclass
class TrainStats:
    """Totals of a training run: episodes ended, of which failed, and env steps."""

    episodes: jax.Array
    failures: jax.Array
    env_steps: jax.Array
    return_sum: jax.Array  # summed return of the episodes that ended


def _select(mask: jax.Array, a: Any, b: Any) -> Any:
    """Per-env `where` over two batched pytrees (mask (B,))."""
    def pick(x, y):
        m = mask.reshape(mask.shape + (1,) * (x.ndim - 1))
        return jnp.where(m, x, y)
    return jax.tree.map(pick, a, b)


@struct.dataclass
class TrainCarry:
    """Everything a training run carries from one segment to the next: the Q-table,
    each env's state, push params, start state and running return, and the totals.
    It is a pytree of arrays, so it can be checkpointed and resumed."""

    q: jax.Array
    state: Any
    start: Any
    params: Any
    ret: jax.Array
    stats: TrainStats


def train_init(env: Any, disc: Discretiser, key: jax.Array, params_fn: ParamsFn,
               num_envs: int, q: jax.Array | None = None, q_init: float = 0.0) -> TrainCarry:
    """`num_envs` envs at their reset state with fresh push params, and a Q-table
    (`q`, or a new one filled with `q_init`; see `qlearning.init`)."""
    if q is None:
        q = qlearning.init(disc.num_states, env.num_actions, q_init)
    k_init, k_params = jax.random.split(key)
    params = jax.vmap(params_fn)(jax.random.split(k_params, num_envs))
    start = jax.vmap(env.reset)(jax.random.split(k_init, num_envs), params)
    zero = jnp.zeros((), jnp.float32)
    return TrainCarry(q=q, state=start, start=start, params=params,
                      ret=jnp.zeros(num_envs, jnp.float32),
                      stats=TrainStats(zero, zero, zero, zero))


def train_segment(env: Any, disc: Discretiser, config: QLearningConfig, carry: TrainCarry,
                  key: jax.Array, params_fn: ParamsFn, num_steps: int,
                  chunk_size: int = DEFAULT_CHUNK, mirror: bool = True,
                  devices: int = 0) -> TrainCarry:
    """`num_steps` control steps of Q-learning for every env of `carry`, all acting on
    one shared Q-table. An ended episode restarts at once from its start state with
    new params from `params_fn(key)`. With `mirror` and an env that has
    `mirror(obs, action)` (a symmetry of the robot), every transition also updates the
    table as its mirror image. The env steps are spread over `devices` JAX devices
    (0: all); the table update sees every env's transition, in env order."""
    num_envs = carry.ret.shape[0]
    step_all = sharded_vmap(env.step, chunk_size, devices)
    use_mirror = mirror and hasattr(env, "mirror")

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
        ret = ret + reward
        endf = ended.astype(jnp.float32)
        stats = TrainStats(episodes=stats.episodes + endf.sum(),
                           failures=stats.failures + (endf * terminal).sum(),
                           env_steps=stats.env_steps + num_envs,
                           return_sum=stats.return_sum + (endf * ret).sum())
        return q, stats, jnp.where(ended, 0.0, ret)

    learn_everywhere = on_every_device(learn, devices)

    def body(c: TrainCarry, key):
        k_act, k_new = jax.random.split(key)
        # The physics is spread over the devices; the table update and the totals are
        # computed whole on every device from all the transitions (`on_every_device`
        # gathers them), so that they are the one-device numbers whatever the count.
        a = jax.vmap(qlearning.act, in_axes=(None, 0, 0, None))(
            c.q, disc(c.state.obs), jax.random.split(k_act, num_envs), config.epsilon)
        nxt = step_all(c.state, a, c.params)
        ended = nxt.done > 0
        q, stats, ret = learn_everywhere(c.q, c.stats, c.ret, c.state.obs, a, nxt.reward,
                                         nxt.obs, nxt.failed, ended)
        new_params = jax.vmap(params_fn)(jax.random.split(k_new, num_envs))
        return TrainCarry(q=q, state=_select(ended, c.start, nxt), start=c.start,
                          params=_select(ended, new_params, c.params), ret=ret,
                          stats=stats), None

    carry, _ = jax.lax.scan(body, carry, jax.random.split(key, num_steps))
    return carry


def train_q(env: Any, disc: Discretiser, config: QLearningConfig, key: jax.Array,
            params_fn: ParamsFn, num_envs: int, num_steps: int,
            q: jax.Array | None = None, chunk_size: int = DEFAULT_CHUNK,
            mirror: bool = True, q_init: float = 0.0,
            devices: int = 0) -> tuple[jax.Array, TrainStats]:
    """Q-learning with `num_envs` envs acting in parallel on one shared Q-table for
    `num_steps` control steps each (`train_init` then one `train_segment`).

    Returns the Q-table and run totals. Jit it with `env`, `disc`, `params_fn`,
    `num_envs`, `num_steps` and `chunk_size` static (close over them).
    """
    k_init, k_loop = jax.random.split(key)
    carry = train_init(env, disc, k_init, params_fn, num_envs, q, q_init)
    carry = train_segment(env, disc, config, carry, k_loop, params_fn, num_steps,
                          chunk_size, mirror, devices)
    return carry.q, carry.stats


@struct.dataclass
class EpisodeOutcome:
    """How one evaluation episode ended (all floats, 1.0 = yes)."""

    survived: jax.Array
    floor_contact: jax.Array
    nonfinite: jax.Array
    steps: jax.Array      # control steps until failure, or the full episode
    episode_return: jax.Array


def episode(env: Any, disc: Discretiser, q: jax.Array, use_q: jax.Array, params: Any,
            key: jax.Array) -> EpisodeOutcome:
    """One greedy episode of `env.max_steps` control steps under `params`.

    With `use_q` false the policy is action 0 throughout (the env's "do nothing", e.g.
    arms held); with it true, the greedy action of `q`. `use_q` is traced, so the
    baseline and the learned policy share one compiled program.
    """
    state = env.reset(key, params)

    def body(st, _):
        a = jnp.where(use_q, qlearning.greedy(q, disc(st.obs)), 0)
        nxt = env.step(st, a, params)
        alive = 1.0 - st.done
        return nxt, (alive, alive * nxt.reward)

    last, (alive, rewards) = jax.lax.scan(body, state, None, length=env.max_steps)
    return EpisodeOutcome(survived=1.0 - last.failed,
                          floor_contact=last.info["floor_contact"],
                          nonfinite=last.info["nonfinite"],
                          steps=alive.sum(), episode_return=rewards.sum())


def evaluate(env: Any, disc: Discretiser, q: jax.Array, use_q: jax.Array, params: Any,
             key: jax.Array, q_per_row: bool = False,
             chunk_size: int = DEFAULT_CHUNK, devices: int = 0) -> EpisodeOutcome:
    """`episode` for every row of the batched pytree `params`, spread over `devices`
    JAX devices (0: all), `chunk_size` rows at a time on each. With `q_per_row`, `q` is
    (rows, states, actions): one table per row."""
    n = jax.tree.leaves(params)[0].shape[0]
    keys = jax.random.split(key, n)
    if q_per_row:
        run = lambda qq, p, k: episode(env, disc, qq, use_q, p, k)  # noqa: E731
        return sharded_vmap(run, chunk_size, devices)(q, params, keys)
    run = lambda p, k: episode(env, disc, q, use_q, p, k)  # noqa: E731
    return sharded_vmap(run, chunk_size, devices)(params, keys)
