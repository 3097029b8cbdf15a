"""Control through a learned model by gradient steps on the input (the arm paper's
whiteboard controller): minimise 1/2 ||x_ref - f(x, u)||^2 over u by normalised steps
u <- u - eps g / ||g||, clipped to [u_min, u_max] after each, where f is any
differentiable one-step model. It knows no robot."""
from __future__ import annotations

from typing import Callable

import jax
import jax.numpy as jnp
from flax import struct

Model = Callable[[jax.Array], jax.Array]  # u -> predicted next state


@struct.dataclass
class GradientControl:
    """Step size and count of the search, and the input bounds."""

    step: float
    iterations: int = struct.field(pytree_node=False)
    u_min: jax.Array
    u_max: jax.Array


def cost(model: Model, u: jax.Array, x_ref: jax.Array, weight: jax.Array | float = 1.0) -> jax.Array:
    """1/2 sum weight (x_ref - f(u))^2."""
    return 0.5 * (weight * (x_ref - model(u)) ** 2).sum()


def optimise(control: GradientControl, model: Model, u0: jax.Array, x_ref: jax.Array,
             weight: jax.Array | float = 1.0) -> jax.Array:
    """`iterations` normalised gradient steps on u from u0, kept within the bounds."""
    grad = jax.grad(lambda u: cost(model, u, x_ref, weight))

    def body(u, _):
        g = grad(u)
        u = u - control.step * g / jnp.maximum(jnp.linalg.norm(g), 1e-12)
        return jnp.clip(u, control.u_min, control.u_max), None

    return jax.lax.scan(body, jnp.clip(u0, control.u_min, control.u_max), None,
                        length=control.iterations)[0]
