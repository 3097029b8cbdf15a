"""The `nao` loop the bench times: independent DQN runs (one env each, the paper's
recipe) with their replay memories and gradient steps, as in the experiments."""
from __future__ import annotations

from functools import partial
from typing import Any, Callable

import jax
import jax.numpy as jnp

from mjxbal import envs
from mjxbal.agents.dqn import DQNConfig
from mjxbal.batching import sharded_vmap
from mjxbal.loops import dqn as dqn_loop
from mjxbal.loops.autoreset import restarting


def replayed(env: Any, key: jax.Array, n_control: int, record: Callable[[Any], Any]) -> Any:
    """`record` of one world's states as a DQN run steps them (the paper's task, fresh
    episodes where one ended), random actions choosing (eps0 = 1, as timed here): the
    physics native replays."""
    act = lambda obs, k: jax.random.randint(k, (), 0, env.num_actions)  # noqa: E731
    return restarting(env, act, lambda k: env.default_task(), key, n_control, record)


def training_loop(batch: int, n_control: int, chunk: int, devices: int
                  ) -> tuple[Callable[[jax.Array], Any], Any]:
    """`batch` DQN runs for `n_control` control steps, spread over the devices in
    vmapped chunks; and the env."""
    env = envs.make("nao")
    one = partial(dqn_loop.train_dqn, env, DQNConfig(), task=env.default_task(),
                  num_steps=n_control, max_episodes=10_000)
    runs = sharded_vmap(lambda k, e: one(k, eps0=e).env_steps, chunk, devices)
    return (lambda key: runs(jax.random.split(key, batch), jnp.ones(batch))), env
