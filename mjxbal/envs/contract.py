"""The env contract every mjxbal robot meets, in the spirit of MuJoCo Playground's
`MjxEnv`: pure `reset(key, task)` and `step(state, action, task)` over a `State`
pytree, with the sizes, timing and model the loops and the sweep rely on.

`task` is the env's own per-episode pytree (a push for `ars` and `nao`; a slope, a
nail or a demonstration for later robots): vmap over it for a grid of episodes.
Loops and sweeps read only what is declared here."""
from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import jax
import mujoco
from flax import struct


@struct.dataclass
class State:
    """One env's state: the physics data plus what an agent sees and the episode's status.

    `done` is 1.0 once the episode has ended (failure or time limit); `failed` is 1.0
    when it ended in a failure, `nonfinite` when the physics state held a NaN or Inf
    (which is a failure too). `metrics` holds the env's declared episode quantities under
    the names in its `metric_names`: its other failure reasons, sticky, 1.0 = it happened
    (e.g. `floor_contact`), and measured results (e.g. the arm's arrival velocity).
    `info` is the env's private carry between steps (e.g. a commanded angle); nothing
    outside the env reads it.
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


@runtime_checkable
class Env(Protocol):
    """What an mjxbal env provides. `num_actions` is the number of discrete actions
    (action 0 is the env's "do nothing"), or 0 when `step` takes a continuous action."""

    name: str
    observation_size: int
    num_actions: int
    max_steps: int        # control steps of a full episode
    control_dt: float     # s per control step
    n_substeps: int       # physics steps per control step
    mj_model: mujoco.MjModel
    metric_names: tuple[str, ...]

    def default_task(self) -> Any:
        """The task of the paper's unperturbed episode."""
        ...

    def reset(self, key: jax.Array, task: Any) -> State:
        ...

    def step(self, state: State, action: jax.Array, task: Any) -> State:
        ...


@runtime_checkable
class Mirrored(Protocol):
    """An env with a left-right symmetry: `mirror` maps a transition to its mirror image,
    which a learner may use as a second transition for free."""

    def mirror(self, obs: jax.Array, action: jax.Array) -> tuple[jax.Array, jax.Array]:
        ...
