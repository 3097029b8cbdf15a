"""The push task: a horizontal force pulse on one body, and how it enters the physics."""
from __future__ import annotations

from typing import Any

import jax
import jax.numpy as jnp
from flax import struct


@struct.dataclass
class PushTask:
    """A horizontal push: `impulse` N·s toward `direction` rad (0 = +x, forward;
    pi/2 = +y, left), delivered as a constant force from `time` for `duration` s."""

    direction: jax.Array
    impulse: jax.Array
    time: jax.Array
    duration: jax.Array

    @classmethod
    def make(cls, direction: Any = 0.0, impulse: Any = 0.0, time: Any = 0.2,
             duration: Any = 0.1) -> "PushTask":
        f = lambda x: jnp.asarray(x, jnp.float32)  # noqa: E731
        return cls(f(direction), f(impulse), f(time), f(duration))


def push_force(push: PushTask, physics_step: jax.Array, dt: float) -> jax.Array:
    """World-frame force (3,) of the push pulse at an integer physics step.

    The pulse covers a whole number of physics steps, and its force is scaled so that
    force × (steps × dt) equals the commanded impulse exactly, whatever `duration` is.
    """
    start = jnp.round(push.time / dt).astype(jnp.int32)
    n_steps = jnp.maximum(jnp.round(push.duration / dt).astype(jnp.int32), 1)
    on = (physics_step >= start) & (physics_step < start + n_steps)
    magnitude = push.impulse / (n_steps.astype(jnp.float32) * dt)
    direction = jnp.stack([jnp.cos(push.direction), jnp.sin(push.direction), 0.0])
    return jnp.where(on, magnitude, 0.0) * direction


def apply_body_force(data: Any, body_id: int, force: jax.Array) -> Any:
    """Set `xfrc_applied` so that `force` acts at the body's centre of mass."""
    xfrc = jnp.zeros_like(data.xfrc_applied).at[body_id, :3].set(force)
    return data.replace(xfrc_applied=xfrc)
