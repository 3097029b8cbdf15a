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
from mjxbal.loops.rollout import constant, rollout


def training_loop(batch: int, n_control: int, chunk: int, devices: int
                  ) -> tuple[Callable[[jax.Array], Any], Any]:
    """`batch` pushed episodes of `n_control` control steps, spread over the devices."""
    env = envs.make("hoap2", max_steps=n_control)

    def one(key):
        direction = jax.random.uniform(key, (), minval=0.0, maxval=2 * jnp.pi)
        task = Hoap2Task.make(push=PushTask.make(direction, 1.0, 0.1, 0.1))
        trace = rollout(env, constant(1), key, task, n_control)   # ankle + hip
        # what the physics decided (a bare step counter would let XLA drop the physics)
        return trace.end_step + trace.metrics["peak_hip_weight"]

    runs = sharded_vmap(one, chunk, devices)
    return (lambda key: runs(jax.random.split(key, batch))), env
