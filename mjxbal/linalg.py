"""Cholesky solves for the vmapped MJX step without LAPACK.

MJX solves with a Cholesky factor several times per physics step (the smooth
acceleration, the Newton solver's search direction at its start and at each iteration,
the implicit integrator), each through `jax.scipy.linalg.cho_solve`: two batched LAPACK
triangular solves per call. For the step's small systems (one per world, 8-33 dofs) the
forward and back substitution written out in `jnp`, with the worlds in the last axis so
that each row operation is one vector operation across them, is the cheaper program on
the CPU (docs/speed.md). The factorisation itself stays LAPACK's: written the same
way it was slower at the step's chunk sizes, and much slower to compile.

`substitution_solves()` routes `cho_solve` through `cho_solve_lower` while a physics
step is traced; the factor is the same, so the solution differs from LAPACK's only in
float round-off (the order of the sums)."""
from __future__ import annotations

import contextlib
from unittest import mock

import jax
import jax.numpy as jnp
import jax.scipy.linalg
import numpy as np


def substitute(lower: jax.Array, b: jax.Array) -> jax.Array:
    """x with L Lᵀ x = b, for L `lower` [n, n, *lanes] (zero above its diagonal) and b
    [n, *lanes]: forward substitution column by column, then back substitution row by
    row, every step one vector operation over the lanes."""
    n = lower.shape[0]
    rest, ys = b, []
    for k in range(n):
        y = rest[k] / lower[k, k]
        ys.append(y)
        rest = rest - lower[:, k] * y            # the column is zero above row k
    rest = jnp.stack(ys)
    above = np.arange(n).reshape((n,) + (1,) * (b.ndim - 1))
    xs: list = [None] * n
    for i in reversed(range(n)):
        x = rest[i] / lower[i, i]
        xs[i] = x
        rest = rest - jnp.where(above < i, lower[i], 0.0) * x
    return jnp.stack(xs)


@jax.custom_batching.custom_vmap
def cho_solve_lower(lower: jax.Array, b: jax.Array) -> jax.Array:
    """x with L Lᵀ x = b for one system (L [n, n], lower triangular; b [n])."""
    return substitute(lower[..., None], b[..., None])[..., 0]


@cho_solve_lower.def_vmap
def _cho_solve_lower_batched(axis_size: int, in_batched, lower, b):
    """The batch moved to the last axis, the lanes of `substitute`."""
    lower_batched, b_batched = in_batched
    lower = jnp.moveaxis(lower, 0, -1) if lower_batched else \
        jnp.broadcast_to(lower[..., None], lower.shape + (axis_size,))
    b = jnp.moveaxis(b, 0, -1) if b_batched else jnp.broadcast_to(b[..., None], b.shape + (axis_size,))
    return jnp.moveaxis(substitute(lower, b), -1, 0), True


_LAPACK_CHO_SOLVE = jax.scipy.linalg.cho_solve


def cho_solve(c_and_lower: tuple[jax.Array, bool], b: jax.Array, **kwargs) -> jax.Array:
    """`jax.scipy.linalg.cho_solve`'s signature and result, by substitution for one
    right-hand side; other shapes go to LAPACK."""
    c, lower = c_and_lower
    if c.ndim != 2 or b.ndim != 1:
        return _LAPACK_CHO_SOLVE(c_and_lower, b, **kwargs)
    factor = c if lower else c.T
    return cho_solve_lower(jnp.tril(factor), b)   # the other triangle is unspecified


def substitution_solves() -> contextlib.AbstractContextManager:
    """Within it, `jax.scipy.linalg.cho_solve` (which MJX's step calls) is `cho_solve`;
    used only around tracing a physics step (nested uses restore what they found)."""
    return mock.patch.object(jax.scipy.linalg, "cho_solve", cho_solve)
