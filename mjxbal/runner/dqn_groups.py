"""A group of DQN runs (one sharded, vmapped program from `loops.dqn`) trained as
checkpointed pieces: the runner's sequence of segments, stopped once every run has its
episodes."""
from __future__ import annotations

from typing import Any

import jax
import numpy as np

from mjxbal.agents.dqn import DQNConfig
from mjxbal.envs.contract import Env
from mjxbal.loops import dqn as dqn_loop
from mjxbal.runner.pieces import Runner


def train_dqn_group(runner: Runner, env: Env, config: DQNConfig, hypers: Any, key: jax.Array,
                    episodes: int, max_steps: int, segment: int, devices: int,
                    name: str) -> dqn_loop.DQNRun:
    """One run per row of `hypers` (keys split from `key`), trained as checkpointed
    segments of `segment` steps until every run has `episodes` episodes (or
    `max_steps`); returns the batched `DQNRun`."""
    rows = jax.tree.leaves(hypers)[0].shape[0]
    task = env.default_task()
    start = jax.jit(dqn_loop.group_start(env, config, task, episodes, rows, devices))
    carry = start(jax.random.split(key, rows), hypers)
    seg = dqn_loop.group_segment(env, config, task, segment, episodes, rows, devices)
    note = lambda c: (f"episodes done {np.asarray(c.episodes_done).min()}-"  # noqa: E731
                      f"{np.asarray(c.episodes_done).max()} of {episodes} ({rows} runs)")
    carry = runner.sequence(name, f"{name} segment", lambda c, i: seg(c), carry,
                            -(-max_steps // segment), segment * rows,
                            finished=lambda c: dqn_loop.group_finished(c, episodes),
                            note=note)
    return dqn_loop.group_result(carry)
