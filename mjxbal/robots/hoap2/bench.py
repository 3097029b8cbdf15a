"""The `hoap2` loop the bench times: the standing robot's balance controller (ankle +
hip) under a push, as the sweep runs it, one episode per env."""
from __future__ import annotations

from typing import Any

import jax
import jax.numpy as jnp

from mjxbal.envs.hoap2.env import Hoap2Task
from mjxbal.envs.push import PushTask
from mjxbal.loops.rollout import Trace, constant, rollout
from mjxbal.robots import episode_bench


def episode(env: Any, key: jax.Array, n_control: int) -> Trace:
    """One world's pushed episode (ankle + hip): what MJX times and native replays."""
    direction = jax.random.uniform(key, (), minval=0.0, maxval=2 * jnp.pi)
    task = Hoap2Task.make(push=PushTask.make(direction, 1.0, 0.1, 0.1))
    return rollout(env, constant(1), key, task, n_control)


replayed = episode_bench.replayed(episode)
training_loop = episode_bench.training_loop("hoap2", episode, "peak_hip_weight")
