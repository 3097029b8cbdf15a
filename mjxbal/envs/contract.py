"""The env contract every mjxbal robot meets, in the spirit of MuJoCo Playground's
`MjxEnv` and gymnax's `Environment`: pure `reset(key, task)` and `step(state, action,
task)` over a `State` pytree, with the field's names for what a caller relies on.

- `dt` is the control period (s per `step`), `sim_dt` the physics step, `n_substeps`
  physics steps per control step; an episode lasts `max_steps` control steps
  (`episode_time` s), and `steps_for(seconds)` turns a duration into control steps, so
  no caller multiplies by a period.
- `action_spec` is `Discrete(n)` (one integer, 0 .. n-1; action 0 is the env's "do
  nothing") or `Box(shape, low, high)` (floats); `step` refuses an action of another
  shape or kind when it is traced, in one clear message.
- `task` is the env's own per-episode pytree (a push, a slope, a velocity window, a
  demonstration): vmap over it for a grid of episodes. Left out, it is the env's
  `default_task()`, the paper's unperturbed episode.

An env subclasses `Env` and writes only its physics, observation, reward, failure test
and metrics (`reset_env`, `step_env`); `Env.step` does what every env needs around them
(the non-finite test, done / failed / nonfinite / the step count, the time limit), as
gymnax's `step` does around `step_env`. Loops and sweeps read only what is declared
here."""
from __future__ import annotations

import abc
import dataclasses
from typing import Any, Generic, NamedTuple, Protocol, TypeVar, runtime_checkable

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
from flax import struct

TaskT = TypeVar("TaskT")


@struct.dataclass
class State:
    """One env's state: the physics data plus what an agent sees and the episode's status.

    `done` is 1.0 once the episode has ended (failure, time limit or the env's own end);
    `failed` is 1.0 when it ended in a failure, `nonfinite` when the physics state held a
    NaN or Inf (which is a failure too). `metrics` holds the env's declared episode
    quantities under the names in its `metric_names`: its other failure reasons, sticky,
    1.0 = it happened (e.g. `floor_contact`), and measured results (e.g. the arm's arrival
    velocity). `info` is the env's private carry between steps (e.g. a commanded angle);
    nothing outside the env reads it.
    """

    data: Any
    obs: jax.Array
    reward: jax.Array
    done: jax.Array
    failed: jax.Array
    nonfinite: jax.Array
    step: jax.Array  # control steps taken in this episode (int32)
    metrics: dict[str, jax.Array] = struct.field(default_factory=dict)
    info: dict[str, Any] = struct.field(default_factory=dict)


@dataclasses.dataclass(frozen=True)
class Discrete:
    """`n` discrete actions, one integer 0 .. n-1 per step; 0 is the env's "do nothing"."""

    n: int
    shape: tuple[int, ...] = ()

    def check(self, env: str, action: Any) -> jax.Array:
        """`action` as int32; TypeError at trace time when it is not one integer. A value
        outside 0..n-1, which tracing cannot see, is clipped into it (as a table lookup
        would), so every env reads it the same way."""
        a = jnp.asarray(action)
        if a.shape != () or not jnp.issubdtype(a.dtype, jnp.integer):
            raise TypeError(f"{env}: a discrete action is one integer in 0..{self.n - 1} "
                            f"(shape (), an integer dtype), got shape {a.shape} {a.dtype}")
        return jnp.clip(a.astype(jnp.int32), 0, self.n - 1)

    def sample(self, key: jax.Array) -> jax.Array:
        return jax.random.randint(key, (), 0, self.n, jnp.int32)


@dataclasses.dataclass(frozen=True)
class Box:
    """A continuous action of `shape`, each entry within [low, high] (the env clips)."""

    shape: tuple[int, ...]
    low: tuple[float, ...] | float = -np.inf
    high: tuple[float, ...] | float = np.inf

    @property
    def size(self) -> int:
        return int(np.prod(self.shape, dtype=int))

    def check(self, env: str, action: Any) -> jax.Array:
        """`action` as float32; TypeError at trace time for another shape or an integer."""
        a = jnp.asarray(action)
        if a.shape != self.shape or not jnp.issubdtype(a.dtype, jnp.floating):
            raise TypeError(f"{env}: a continuous action is floats of shape {self.shape}, "
                            f"got shape {a.shape} {a.dtype}")
        return a.astype(jnp.float32)

    def bounds(self) -> tuple[jax.Array, jax.Array, jax.Array]:
        """`low` and `high` broadcast to the shape (float32), and where both are finite."""
        low = jnp.broadcast_to(jnp.asarray(self.low, jnp.float32), self.shape)
        high = jnp.broadcast_to(jnp.asarray(self.high, jnp.float32), self.shape)
        return low, high, jnp.isfinite(low) & jnp.isfinite(high)

    def sample(self, key: jax.Array) -> jax.Array:
        low, high, finite = self.bounds()
        u = jax.random.uniform(key, self.shape)
        return jnp.where(finite, low + u * (high - low), jax.random.normal(key, self.shape))


ActionSpec = Discrete | Box


class Start(NamedTuple):
    """What an env's `reset_env` gives: the physics data, the first observation, the
    metrics' starting values (missing ones start at 0) and the env's private carry."""

    data: Any
    obs: jax.Array
    metrics: dict[str, jax.Array] = {}
    info: dict[str, Any] = {}


class Transition(NamedTuple):
    """What an env's `step_env` gives for one control period: the new physics data, the
    observation, the reward, whether this step failed (its own failure test; non-finite
    physics is added by `Env.step`), the metrics, the private carry, and whether the
    episode ends here for a reason of the env's own (e.g. a goal reached)."""

    data: Any
    obs: jax.Array
    reward: jax.Array
    failure: jax.Array
    metrics: dict[str, jax.Array] = {}
    info: dict[str, Any] = {}
    end: jax.Array | bool = False


class Env(abc.ABC, Generic[TaskT]):
    """The base every mjxbal env subclasses (see the module docstring). Subclasses set
    `name`, `action_spec`, `observation_size`, `metric_names`, `mj_model` / `model`, and
    call `set_timing` in their constructor."""

    name: str
    config_type: type            # the frozen dataclass of its settings (`mjxbal.make` fills it)
    action_spec: ActionSpec
    observation_size: int
    metric_names: tuple[str, ...] = ()
    mj_model: mujoco.MjModel
    model: Any                   # the mjx.Model
    failure_reward: float = 0.0  # the reward of a step whose physics turned non-finite
    sim_dt: float
    n_substeps: int
    max_steps: int

    # ---- timing ----------------------------------------------------------------------
    def set_timing(self, control_dt: float, episode_time: float | None = None,
                   max_steps: int | None = None) -> None:
        """`sim_dt` from the model, `n_substeps` from `control_dt` (a whole number of
        physics steps, else ValueError), and `max_steps`: given, or from `episode_time` s."""
        self.sim_dt = float(self.mj_model.opt.timestep)
        self.n_substeps = round(control_dt / self.sim_dt)
        if self.n_substeps < 1 or abs(self.n_substeps * self.sim_dt - control_dt) > 1e-6:
            raise ValueError(f"{self.name}: control period {control_dt} s is not a whole "
                             f"number of {self.sim_dt} s physics steps")
        if episode_time is None and max_steps is None:
            raise ValueError(f"{self.name}: give the episode in seconds or in steps")
        self.max_steps = int(max_steps if max_steps is not None else self.steps_for(episode_time))

    @property
    def dt(self) -> float:
        """The control period, s per `step` (the field's `dt`; `sim_dt` is the physics)."""
        return self.n_substeps * self.sim_dt

    @property
    def episode_time(self) -> float:
        return self.max_steps * self.dt

    def steps_for(self, seconds: float) -> int:
        """Control steps in `seconds` (rounded to the nearest)."""
        return int(round(seconds / self.dt))

    @property
    def num_actions(self) -> int:
        """The discrete action count (0 for a continuous action): what tabular learners size by."""
        return self.action_spec.n if isinstance(self.action_spec, Discrete) else 0

    # ---- what a subclass writes ------------------------------------------------------
    @abc.abstractmethod
    def default_task(self) -> TaskT:
        """The task of the paper's unperturbed episode."""

    @abc.abstractmethod
    def reset_env(self, key: jax.Array, task: TaskT) -> Start:
        ...

    @abc.abstractmethod
    def step_env(self, state: State, action: jax.Array, task: TaskT) -> Transition:
        ...

    # ---- the template ----------------------------------------------------------------
    def reset(self, key: jax.Array, task: TaskT | None = None) -> State:
        """The start of an episode of `task` (the default task if left out)."""
        task = self.default_task() if task is None else task
        start = self.reset_env(key, task)
        zero = jnp.zeros((), jnp.float32)
        metrics = {m: zero for m in self.metric_names} | dict(start.metrics)
        return State(data=start.data, obs=jnp.asarray(start.obs, jnp.float32), reward=zero,
                     done=zero, failed=zero, nonfinite=zero, step=jnp.zeros((), jnp.int32),
                     metrics=metrics, info=dict(start.info))

    def step(self, state: State, action: Any, task: TaskT | None = None) -> State:
        """One control period: the env's `step_env` on the checked action, then
        `_finish`."""
        task = self.default_task() if task is None else task
        return self._finish(state, self.step_env(state, self.action_spec.check(self.name, action),
                                                 task))

    def _finish(self, state: State, t: Transition) -> State:
        """The state after transition `t`: the non-finite test (a failure, with the
        observation zeroed and `failure_reward`), the sticky flags, the step count and
        the time limit."""
        finite = is_finite(t.data)
        failed_now = (jnp.asarray(t.failure) > 0) | ~finite
        step = state.step + 1
        failed = jnp.maximum(state.failed, failed_now.astype(jnp.float32))
        ended = (failed > 0) | (step >= self.max_steps) | (jnp.asarray(t.end) > 0)
        f32 = lambda x: jnp.asarray(x, jnp.float32)  # noqa: E731
        return State(data=t.data, obs=f32(jnp.where(finite, t.obs, 0.0)),
                     reward=f32(jnp.where(finite, t.reward, self.failure_reward)),
                     done=f32(ended), failed=failed,
                     nonfinite=jnp.maximum(state.nonfinite, f32(~finite)), step=step,
                     metrics={k: f32(v) for k, v in t.metrics.items()}, info=dict(t.info))


def is_finite(data: Any) -> jax.Array:
    """True when the physics state holds no NaN or Inf."""
    return jnp.isfinite(data.qpos).all() & jnp.isfinite(data.qvel).all()


@runtime_checkable
class Mirrored(Protocol):
    """An env with a left-right symmetry: `mirror` maps a transition to its mirror image
    (`mirror_action[a]` is the mirror of action a), which a learner may use as a second
    transition for free."""

    mirror_action: jax.Array

    def mirror(self, obs: jax.Array, action: jax.Array) -> tuple[jax.Array, jax.Array]:
        ...
