"""An mjxbal env as a gymnax `Environment` (gymnax 1.1's API: `reset(key, params)`,
`step(key, state, action, params) -> (obs, state, reward, terminated, truncated,
info)`), for PureJaxRL-style algorithms (`compat.ppo` is one).

The task is `EnvParams.task`, as gymnax keeps what configures the dynamics in its
params (vmap over params for a batch of tasks); with a `task_fn` every reset draws a
fresh task instead (a new push per episode, as the sweeps train). `terminated` is the
env's own end (a fall, a non-finite state, an env's goal), `truncated` the time limit
`params.max_steps_in_episode` (the env's `max_steps` by default). The action space is
the env's: `Discrete(n)`, or a `Box` of its bounds."""
from __future__ import annotations

from typing import Any

import jax
import jax.numpy as jnp
from flax import struct
from gymnax.environments import environment, spaces

from mjxbal.compat import episodes
from mjxbal.envs.contract import Box, Env


@struct.dataclass
class EnvState(environment.EnvState):
    """gymnax's state (`time`, steps into the episode) and the mjxbal episode."""

    episode: episodes.Episode


@struct.dataclass
class EnvParams(environment.EnvParams):
    """The episode's task (None: `task_fn` draws one at each reset, or the env's default
    task) and gymnax's time limit."""

    task: Any = None


class GymnaxEnv(environment.Environment[EnvState, EnvParams]):
    """`env` as a gymnax `Environment` (see the module)."""

    def __init__(self, env: Env, task_fn: episodes.TaskFn | None = None):
        self.env = env
        self.task_fn = task_fn

    @property
    def name(self) -> str:
        return f"mjxbal-{self.env.name}"

    @property
    def default_params(self) -> EnvParams:
        task = None if self.task_fn is not None else self.env.default_task()
        return EnvParams(max_steps_in_episode=int(self.env.max_steps), task=task)

    def reset_env(self, key: jax.Array, params: EnvParams) -> tuple[jax.Array, EnvState]:
        fixed = params.task
        task_fn = (lambda _: fixed) if fixed is not None else \
            episodes.default_tasks(self.env, self.task_fn)
        episode = episodes.fresh(self.env, task_fn, key)
        return episode.state.obs, EnvState(time=jnp.zeros((), jnp.int32), episode=episode)

    def step_env(self, key: jax.Array, state: EnvState, action: Any, params: EnvParams
                 ) -> tuple[jax.Array, EnvState, jax.Array, jax.Array, dict[str, Any]]:
        del key   # the env's own noise comes from its reset key
        before = state.episode
        after = self.env.step(before.state, action, before.task)
        new = EnvState(time=state.time + 1, episode=before.replace(state=after))
        info = episodes.flag_changes(self.env, before.state, after)
        return after.obs, new, after.reward, self.is_terminated(new, params), info

    def observe(self, key: jax.Array, state: EnvState, action: Any, params: EnvParams) -> jax.Array:
        return state.episode.state.obs

    def is_terminated(self, state: EnvState, params: EnvParams) -> jax.Array:
        s = state.episode.state
        return (s.done > 0) & ~episodes.time_limited(self.env, s)

    @property
    def num_actions(self) -> int:
        return episodes.action_size(self.env)

    def action_space(self, params: EnvParams | None = None) -> spaces.Space:
        spec = self.env.action_spec
        if isinstance(spec, Box):
            return spaces.Box(spec.low, spec.high, spec.shape)
        return spaces.Discrete(spec.n)

    def observation_space(self, params: EnvParams | None = None) -> spaces.Box:
        return spaces.Box(-jnp.inf, jnp.inf, (int(self.env.observation_size),))
