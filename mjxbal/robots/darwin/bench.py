"""The `darwin` loop the bench times: walks of the full 20-servo robot on the gait with
the RL pitch correction (a table per walk), as the ramp and push evaluations run."""
from __future__ import annotations

from typing import Any

import jax
import jax.numpy as jnp

from mjxbal.agents import qlearning
from mjxbal.envs.darwin.env import DarwinTask
from mjxbal.envs.darwin.gait import GaitParams
from mjxbal.loops.rollout import Trace, rollout
from mjxbal.robots import episode_bench
from mjxbal.robots.darwin import learning
from mjxbal.robots.darwin.study import STEP_LENGTH


def episode(env: Any, key: jax.Array, n_control: int) -> Trace:
    """One world's walk on the gait with the RL pitch correction (a fresh table): what
    MJX times and native replays."""
    q = qlearning.init_uniform(key, learning.NUM_STATES, len(learning.ACTIONS))
    task = DarwinTask.make(gait=GaitParams(step_length=STEP_LENGTH))
    return rollout(env, learning.correction(q, jnp.asarray(True)), key, task, n_control)


replayed = episode_bench.replayed(episode)
training_loop = episode_bench.training_loop("darwin", episode, "distance")
