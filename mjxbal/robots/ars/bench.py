"""The `ars` loop the bench times, as the sweep trains: one learner's envs on its
mirror-symmetric Q-table with the env's leg controller, push, features, rewards, act
and table update."""
from __future__ import annotations

from typing import Any, Callable

import jax
import jax.numpy as jnp

from mjxbal import envs
from mjxbal.agents import QLearningConfig, qlearning
from mjxbal.envs.push_curriculum import PushSampler
from mjxbal.loops import mirror_qlearning as mql
from mjxbal.loops.autoreset import restarting
from mjxbal.robots.ars.sweep import discretiser, mirror


def pushes() -> PushSampler:
    """The training pushes: uniform on [0, 40] N·s in a uniform direction."""
    return PushSampler.make(jnp.zeros(1, bool), 40.0)


def replayed(env: Any, key: jax.Array, n_control: int, record: Callable[[Any], Any]) -> Any:
    """`record` of one world's states as the loop steps them (training pushes, fresh
    episodes where one ended), a learner at its start choosing (epsilon-greedy about the
    baseline action of a blank table): the physics native replays."""
    epsilon = QLearningConfig().epsilon
    act = lambda obs, k: qlearning.explore(jnp.int32(0), env.num_actions, k, epsilon)  # noqa: E731
    draw = lambda k: pushes().draw(k, jnp.int32(0))  # noqa: E731
    return restarting(env, act, draw, key, n_control, record)


def training_loop(batch: int, n_control: int, chunk: int, devices: int
                  ) -> tuple[Callable[[jax.Array], Any], Any]:
    """`batch` envs learning one table for `n_control` control steps; and the env."""
    env = envs.make("ars")
    disc = discretiser(env, 5)
    sym, sampler = mirror(env, disc), pushes()

    def train(key):
        k_init, k_loop = jax.random.split(key)
        carry = mql.group_init(env, disc, k_init, sampler, 1, batch, env.config.reward_fail)
        carry = mql.group_segment(env, disc, sym, QLearningConfig(), carry, k_loop, n_control,
                                  chunk_size=chunk, devices=devices)
        return carry.q, carry.stats

    return train, env
