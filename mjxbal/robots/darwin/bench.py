"""The `darwin` loop the bench times: walks of the full 20-servo robot on the gait with
the RL pitch correction (a table per walk), as the ramp and push evaluations run."""
from __future__ import annotations

from typing import Any, Callable

import jax
import jax.numpy as jnp

from mjxbal import envs
from mjxbal.agents import qlearning
from mjxbal.batching import sharded_vmap
from mjxbal.envs.darwin.env import DarwinTask
from mjxbal.envs.darwin.gait import GaitParams
from mjxbal.loops.rollout import Trace, recording, rollout
from mjxbal.robots.darwin import learning
from mjxbal.robots.darwin.study import STEP_LENGTH


def episode(env: Any, key: jax.Array, n_control: int) -> Trace:
    """One world's walk on the gait with the RL pitch correction (a fresh table): what
    MJX times and native replays."""
    q = qlearning.init_uniform(key, learning.NUM_STATES, len(learning.ACTIONS))
    task = DarwinTask.make(gait=GaitParams(step_length=STEP_LENGTH))
    return rollout(env, learning.correction(q, jnp.asarray(True)), key, task, n_control)


def replayed(env: Any, key: jax.Array, n_control: int, record: Callable[[Any], Any]) -> Any:
    """`record` of the state before each control step of one world's `episode` (frozen
    once it ended, as MJX steps it on): the physics native replays."""
    with recording(record):
        return episode(env, key, n_control).frames


def training_loop(batch: int, n_control: int, chunk: int, devices: int
                  ) -> tuple[Callable[[jax.Array], Any], Any]:
    """`batch` walks of `n_control` RL steps, spread over the devices in chunks."""
    env = envs.make("darwin", max_steps=n_control)

    def one(key):
        trace = episode(env, key, n_control)
        # what the physics decided (a bare step counter would let XLA drop the physics)
        return trace.end_step + trace.metrics["distance"]

    runs = sharded_vmap(one, chunk, devices)
    return (lambda key: runs(jax.random.split(key, batch))), env
