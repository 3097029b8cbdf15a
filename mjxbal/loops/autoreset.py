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

from typing import Any, Callable, TypeVar

import jax
import jax.numpy as jnp

from mjxbal.batching import tied, tree_where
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


def restarting(env: Env[TaskT], act: Callable[[jax.Array, jax.Array], jax.Array],
               next_task: Callable[[jax.Array], TaskT], key: jax.Array, num_steps: int,
               record: Callable[[State], Any]) -> Any:
    """`record(state)` before each of `num_steps` steps (leading axis: the step) of one
    env run as the training loops run it: `act(obs, key)` choosing, and a fresh episode
    (new key, task `next_task(key)`) wherever one ended, so the states are the mix of
    standing, pushed and failing that a training batch steps through."""
    k_start, k_loop = jax.random.split(key)
    start_task = next_task(jax.random.fold_in(k_start, 1))

    def body(carry, k):
        s, task = carry
        k_act, k_reset, k_task = jax.random.split(k, 3)
        nxt = env.step(s, act(s.obs, k_act), task)
        return auto_reset(env, nxt, k_reset, task, next_task(k_task)), record(s)

    carry = tied((env.reset(k_start, start_task), start_task), (start_task, key))
    _, frames = jax.lax.scan(body, carry, jax.random.split(k_loop, num_steps))
    return frames
