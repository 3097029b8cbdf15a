"""What the brax and gymnax adapters share: episodes that carry their task, fresh
resets, the action mapping and flags that stay flags."""
from __future__ import annotations

from typing import Any, Callable

import jax
import jax.numpy as jnp
from flax import struct

from mjxbal.envs.contract import Box, Discrete, Env, State

TaskFn = Callable[[jax.Array], Any]
FLAGS = ("failed", "nonfinite")   # the contract's sticky flags, beside the env's metrics


@struct.dataclass
class Episode:
    """One env's episode: its mjxbal state and the task it runs (kept together so that
    a trainer's wrapper that swaps in a reset state swaps in its task too)."""

    state: State
    task: Any


def default_tasks(env: Env, task_fn: TaskFn | None) -> TaskFn:
    """`task_fn`, or the env's default task for every episode."""
    return task_fn if task_fn is not None else (lambda key: env.default_task())


def fresh(env: Env, task_fn: TaskFn, key: jax.Array) -> Episode:
    """A new episode: its task drawn from one half of `key`, its reset from the other."""
    k_task, k_reset = jax.random.split(key)
    task = task_fn(k_task)
    return Episode(state=env.reset(k_reset, task), task=task)


def action_size(env: Env) -> int:
    """The continuous action's length a trainer sizes its policy by: the Box's entries,
    or one score per discrete action."""
    spec = env.action_spec
    return spec.size if isinstance(spec, Box) else spec.n


def env_action(env: Env, x: jax.Array) -> jax.Array:
    """A trainer's action in [-1, 1] (clipped) as the env's action: a Box with finite
    bounds gets [-1, 1] stretched onto [low, high] (unbounded entries pass through);
    `Discrete(n)` gets the highest of the n scores."""
    spec = env.action_spec
    if isinstance(spec, Discrete):
        return jnp.argmax(x).astype(jnp.int32)
    x = jnp.reshape(jnp.asarray(x, jnp.float32), spec.shape)
    low, high, finite = spec.bounds()
    stretched = low + (jnp.clip(x, -1.0, 1.0) + 1.0) * 0.5 * (high - low)
    return jnp.where(finite, stretched, x)


def flag_changes(env: Env, before: State, after: State) -> dict[str, jax.Array]:
    """Each flag and metric as its change over the step: the trainers' episode sums
    (brax's EpisodeWrapper and EvalWrapper add a metric up over the episode) are then the
    episode's final value, so a 0/1 flag stays 0/1 instead of counting the steps it held."""
    names = FLAGS + tuple(env.metric_names)
    value = lambda s, n: s.metrics[n] if n in s.metrics else getattr(s, n)  # noqa: E731
    return {n: value(after, n) - value(before, n) for n in names}


def time_limited(env: Env, state: State) -> jax.Array:
    """Whether `state` ended at the time limit and not by a failure (a truncation)."""
    return (state.step >= env.max_steps) & (state.failed == 0)
