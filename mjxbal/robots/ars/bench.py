"""The `ars` loop the bench times: shared Q-learning with the env's leg controller,
push, features, rewards, act and table update."""
from __future__ import annotations

from functools import partial
from typing import Any, Callable

import jax

from mjxbal import envs
from mjxbal.agents import QLearningConfig
from mjxbal.loops import qlearning as ql
from mjxbal.robots.ars.sweep import discretiser, random_push


def training_loop(batch: int, n_control: int, chunk: int, devices: int
                  ) -> tuple[Callable[[jax.Array], Any], Any]:
    """`batch` envs learning one table for `n_control` control steps; and the env."""
    env = envs.make("ars")
    train = partial(ql.train_q, env, discretiser(env, 5), QLearningConfig(),
                    task_fn=random_push(40.0), num_envs=batch, num_steps=n_control,
                    chunk_size=chunk, q_init=env.config.reward_fail, devices=devices)
    return train, env
