"""The `ars` loop the bench times, as the sweep trains: one learner's envs on its
mirror-symmetric Q-table with the env's leg controller, push, features, rewards, act
and table update."""
from __future__ import annotations

from typing import Any, Callable

import jax
import jax.numpy as jnp

from mjxbal import envs
from mjxbal.agents import QLearningConfig
from mjxbal.envs.push_curriculum import PushSampler
from mjxbal.loops import mirror_qlearning as mql
from mjxbal.robots.ars.sweep import discretiser, mirror


def training_loop(batch: int, n_control: int, chunk: int, devices: int
                  ) -> tuple[Callable[[jax.Array], Any], Any]:
    """`batch` envs learning one table for `n_control` control steps; and the env."""
    env = envs.make("ars")
    disc = discretiser(env, 5)
    sym, pushes = mirror(env, disc), PushSampler.make(jnp.zeros(1, bool), 40.0)

    def train(key):
        k_init, k_loop = jax.random.split(key)
        carry = mql.group_init(env, disc, k_init, pushes, 1, batch, env.config.reward_fail)
        carry = mql.group_segment(env, disc, sym, QLearningConfig(), carry, k_loop, n_control,
                                  chunk_size=chunk, devices=devices)
        return carry.q, carry.stats

    return train, env
