"""An mjxbal env as a brax `Env`, for `brax.training.agents.ppo.train` (or `sac.train`)
unchanged, brax's own training wrappers included.

    from brax.training.agents.ppo import train as ppo
    from mjxbal.compat.brax import BraxEnv
    env = BraxEnv(mjxbal.make("ars", arms="continuous"), task_fn=draw_push)
    make_policy, params, metrics = ppo.train(env, num_timesteps=..., episode_length=env.episode_length)

What it does that a thin wrapper would not:
- **Fresh episodes.** Every reset draws a new task (`task_fn(key)`; the env's default
  task without one) and a new key. brax's `AutoResetWrapper` restores the state kept in
  `info["first_pipeline_state"]` / `info["first_obs"]`, which would replay each lane's
  first episode forever; here `step` writes a fresh episode there at every step (and
  starts it itself when the env's episode ends), so whichever wrapper resets a lane, it
  resets to a new episode with its own task.
- **Flags stay flags.** `metrics` holds mjxbal's `failed`, `nonfinite` and the env's
  metrics as their change over the step, so that brax's episode sums are the episode's
  final values (0 or 1 for a flag).
- **Actions in [-1, 1]** (brax's policies squash into it) are mapped onto the env's
  spec (`episodes.env_action`): a Box stretched onto its bounds, a `Discrete(n)` as the
  highest of n scores (`action_size` n).
- `pipeline_state` is an `episodes.Episode` (the mjxbal `State`, whose `data` is the
  `mjx.Data`, and the task); `info["truncation"]` marks the env's own time limit."""
from __future__ import annotations

from typing import Any

import jax
import jax.numpy as jnp
from brax.envs.base import Env as _BraxEnv
from brax.envs.base import State as BraxState

from mjxbal.compat import episodes
from mjxbal.envs.contract import Env


class BraxEnv(_BraxEnv):
    """`env` as a brax `Env` (see the module); `task_fn(key)` draws each episode's task."""

    def __init__(self, env: Env, task_fn: episodes.TaskFn | None = None):
        self.env = env
        self.task_fn = episodes.default_tasks(env, task_fn)

    @property
    def observation_size(self) -> int:
        return int(self.env.observation_size)

    @property
    def action_size(self) -> int:
        return episodes.action_size(self.env)

    @property
    def backend(self) -> str:
        return "mjx"

    @property
    def episode_length(self) -> int:
        """The env's episode in control steps (what `ppo.train`'s `episode_length` wants)."""
        return int(self.env.max_steps)

    @property
    def dt(self) -> float:
        return float(self.env.dt)

    def reset(self, rng: jax.Array) -> BraxState:
        k_now, k_next, k_rng = jax.random.split(rng, 3)
        now = episodes.fresh(self.env, self.task_fn, k_now)
        upcoming = episodes.fresh(self.env, self.task_fn, k_next)
        zero = jnp.zeros((), jnp.float32)
        metrics = {n: zero for n in episodes.FLAGS + tuple(self.env.metric_names)}
        info = {"rng": k_rng, "truncation": zero, "first_pipeline_state": upcoming,
                "first_obs": upcoming.state.obs}
        return BraxState(pipeline_state=now, obs=now.state.obs, reward=zero, done=zero,
                         metrics=metrics, info=info)

    def step(self, state: BraxState, action: jax.Array) -> BraxState:
        episode: episodes.Episode = state.pipeline_state
        after = self.env.step(episode.state, episodes.env_action(self.env, action),
                              episode.task)
        k_next, k_rng = jax.random.split(state.info["rng"])
        upcoming = episodes.fresh(self.env, self.task_fn, k_next)
        done = after.done > 0
        going_on = episodes.Episode(state=after, task=episode.task)
        pick = lambda a, b: jax.tree.map(lambda x, y: jnp.where(done, x, y), a, b)  # noqa: E731
        info = dict(state.info) | {
            "rng": k_rng, "first_pipeline_state": upcoming, "first_obs": upcoming.state.obs,
            "truncation": episodes.time_limited(self.env, after).astype(jnp.float32)}
        return state.replace(pipeline_state=pick(upcoming, going_on),
                             obs=jnp.where(done, upcoming.state.obs, after.obs),
                             reward=after.reward, done=after.done.astype(jnp.float32),
                             metrics=dict(state.metrics)   # a wrapper's own entries kept
                             | episodes.flag_changes(self.env, episode.state, after),
                             info=info)


def policy_actions(env: Env, make_policy: Any, params: Any) -> Any:
    """A trained brax policy (`ppo.train`'s `make_policy` and `params`) as an mjxbal
    rollout `Policy`, deterministic, its actions mapped as in training."""
    from mjxbal.loops.rollout import Policy

    inference = make_policy(params, deterministic=True)

    def act(memory: Any, obs: jax.Array, key: jax.Array) -> tuple[jax.Array, Any]:
        action, _ = inference(obs, key)
        return episodes.env_action(env, action), memory

    return Policy(act=act)
