"""The paper's own protocol on `ars`: one Q-table learned per push (one direction, one
impulse), by one env, episode after episode, and after every few episodes its greedy
policy tried on that push: the learning curve of each cell.

The cells are those where the arms can matter: each direction's baseline threshold and
the few impulses above it. All cells learn in one program, in segments the runner
checkpoints (one curve point each)."""
from __future__ import annotations

from typing import Any

import jax
import jax.numpy as jnp
from flax import struct

from mjxbal.agents import Discretiser, QLearningConfig
from mjxbal.batching import sharded_vmap
from mjxbal.envs.contract import Env
from mjxbal.envs.push import PushTask
from mjxbal.loops import qlearning as ql
from mjxbal.loops.rollout import rollout


@struct.dataclass
class CellsCarry:
    """Every cell's learner (`ql.TrainCarry`, batched over cells), and per cell and
    curve point whether its greedy policy survived its push and the episodes it had
    ended by then."""

    train: Any
    survived: jax.Array
    episodes: jax.Array


def init(env: Env, disc: Discretiser, tasks: PushTask, keys: jax.Array, points: int,
         q_init: float) -> CellsCarry:
    """One fresh table and env per cell (tasks, keys: (cells,))."""
    train = jax.vmap(lambda t, k: ql.train_init(env, disc, k, lambda _: t, 1,
                                                q_init=q_init))(tasks, keys)
    n = keys.shape[0]
    return CellsCarry(train=train, survived=jnp.zeros((n, points)),
                      episodes=jnp.zeros((n, points)))


def segment(env: Env, disc: Discretiser, config: QLearningConfig, carry: CellsCarry,
            tasks: PushTask, keys: jax.Array, point: jax.Array, episodes_each: int,
            chunk: int, devices: int) -> CellsCarry:
    """`episodes_each` episode lengths more of learning in every cell, then its greedy
    policy on its push, written at curve point `point`."""
    def one(train, task, key):
        k_train, k_eval = jax.random.split(jax.random.fold_in(key, point))
        train = ql.train_segment(env, disc, config, train, k_train, lambda _: task,
                                 episodes_each * env.max_steps, chunk_size=1, devices=1)
        trace = rollout(env, ql.greedy_policy(train.q, disc), k_eval, task, env.max_steps)
        return train, trace.survived, train.stats.episodes

    train, ok, episodes = sharded_vmap(one, chunk, devices)(carry.train, tasks, keys)
    return CellsCarry(train=train, survived=carry.survived.at[:, point].set(ok),
                      episodes=carry.episodes.at[:, point].set(episodes))
