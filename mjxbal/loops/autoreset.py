"""The one way a training loop restarts an episode, in the spirit of brax's
`AutoResetWrapper` and gymnax's `Environment.step`, but to a *fresh* episode: where the
episode has ended, the env is reset with a new key (and, if the loop draws one, a new
task), so no lane replays its first episode forever.

Every loop that trains over several episodes (`qlearning`, `mirror_qlearning`,
`trials`, `mc`, `dqn`) calls `auto_reset` once per step; the keys are the loop's own, so
a loop's random stream is what it decides. Both branches are computed and one is
selected (as a `lax.cond` becomes under `vmap`), so the helper is the same jitted,
vmapped or scanned."""
from __future__ import annotations

from typing import TypeVar

import jax
import jax.numpy as jnp

from mjxbal.batching import tree_where
from mjxbal.envs.contract import Env, State

TaskT = TypeVar("TaskT")


def auto_reset(env: Env[TaskT], state: State, key: jax.Array, task: TaskT,
               next_task: TaskT | None = None, ended: jax.Array | None = None
               ) -> tuple[State, TaskT]:
    """The state and task to continue from after a step: where the episode `ended`
    (default: `state.done`), `env.reset(key, task')` with task' = `next_task` if given,
    else `task`; elsewhere `state` and `task` as they are. One env (unbatched): vmap it
    for a batch of envs (`next_task` None vmaps as an empty pytree)."""
    ended = state.done > 0 if ended is None else jnp.asarray(ended)
    task = task if next_task is None else tree_where(ended, next_task, task)
    fresh = env.reset(key, task)
    return tree_where(ended, fresh, state), task

