"""The `hoap2` loop the bench times: the standing robot's balance controller (ankle +
hip) under a push, as the sweep runs it, one episode per env."""
from __future__ import annotations

from typing import Any, Callable

import jax
import jax.numpy as jnp

from mjxbal import envs
from mjxbal.batching import sharded_vmap
from mjxbal.envs.hoap2.env import Hoap2Task
from mjxbal.envs.push import PushTask
from mjxbal.loops.rollout import Trace, constant, recording, rollout


def episode(env: Any, key: jax.Array, n_control: int) -> Trace:
    """One world's pushed episode (ankle + hip): what MJX times and native replays."""
    direction = jax.random.uniform(key, (), minval=0.0, maxval=2 * jnp.pi)
    task = Hoap2Task.make(push=PushTask.make(direction, 1.0, 0.1, 0.1))
    return rollout(env, constant(1), key, task, n_control)


def replayed(env: Any, key: jax.Array, n_control: int, record: Callable[[Any], Any]) -> Any:
    """`record` of the state before each control step of one world's `episode` (frozen
    once it ended, as MJX steps it on): the physics native replays."""
    with recording(record):
        return episode(env, key, n_control).frames


def training_loop(batch: int, n_control: int, chunk: int, devices: int
                  ) -> tuple[Callable[[jax.Array], Any], Any]:
    """`batch` pushed episodes of `n_control` control steps, spread over the devices."""
    env = envs.make("hoap2", max_steps=n_control)

    def one(key):
        trace = episode(env, key, n_control)
        # what the physics decided (a bare step counter would let XLA drop the physics)
        return trace.end_step + trace.metrics["peak_hip_weight"]

    runs = sharded_vmap(one, chunk, devices)
    return (lambda key: runs(jax.random.split(key, batch))), env
