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
from mjxbal.batching import DEFAULT_CHUNK, chunked_vmap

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


def train_q(env: Any, disc: Discretiser, config: QLearningConfig, key: jax.Array,
            params_fn: ParamsFn, num_envs: int, num_steps: int,
            q: jax.Array | None = None, chunk_size: int = DEFAULT_CHUNK
            ) -> tuple[jax.Array, TrainStats]:
    """Q-learning with `num_envs` envs acting in parallel on one shared Q-table for
    `num_steps` control steps each. Each new episode draws its params from
    `params_fn(key)`; an ended episode restarts from its reset state at once.

    Returns the Q-table and run totals. Jit it with `env`, `disc`, `params_fn`,
    `num_envs`, `num_steps` and `chunk_size` static (see `make_train`).
    """
    if q is None:
        q = qlearning.init(disc.num_states, env.num_actions)
    k_init, k_params, k_loop = jax.random.split(key, 3)
    params = jax.vmap(params_fn)(jax.random.split(k_params, num_envs))
    start = jax.vmap(env.reset)(jax.random.split(k_init, num_envs), params)
    step_all = chunked_vmap(env.step, chunk_size)
    zero = jnp.zeros((), jnp.float32)
    stats = TrainStats(zero, zero, zero, zero)

    def body(carry, key):
        q, state, params, ret, stats = carry
        k_act, k_new = jax.random.split(key)
        s = disc(state.obs)
        a = jax.vmap(qlearning.act, in_axes=(None, 0, 0, None))(
            q, s, jax.random.split(k_act, num_envs), config.epsilon)
        nxt = step_all(state, a, params)
        terminal = nxt.failed
        q = qlearning.update(q, s, a, nxt.reward, disc(nxt.obs), terminal, config)
        ret = ret + nxt.reward
        ended = nxt.done > 0
        endf = ended.astype(jnp.float32)
        stats = TrainStats(
            episodes=stats.episodes + endf.sum(),
            failures=stats.failures + (endf * terminal).sum(),
            env_steps=stats.env_steps + num_envs,
            return_sum=stats.return_sum + (endf * ret).sum())
        new_params = jax.vmap(params_fn)(jax.random.split(k_new, num_envs))
        params = _select(ended, new_params, params)
        state = _select(ended, start, nxt)
        ret = jnp.where(ended, 0.0, ret)
        return (q, state, params, ret, stats), None

    carry = (q, start, params, jnp.zeros(num_envs), stats)
    (q, _, _, _, stats), _ = jax.lax.scan(body, carry, jax.random.split(k_loop, num_steps))
    return q, stats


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
             chunk_size: int = DEFAULT_CHUNK) -> EpisodeOutcome:
    """`episode` for every row of the batched pytree `params`, `chunk_size` rows at a
    time. With `q_per_row`, `q` is (rows, states, actions): one table per row."""
    n = jax.tree.leaves(params)[0].shape[0]
    keys = jax.random.split(key, n)
    if q_per_row:
        run = lambda qq, p, k: episode(env, disc, qq, use_q, p, k)  # noqa: E731
        return chunked_vmap(run, chunk_size)(q, params, keys)
    run = lambda p, k: episode(env, disc, q, use_q, p, k)  # noqa: E731
    return chunked_vmap(run, chunk_size)(params, keys)
