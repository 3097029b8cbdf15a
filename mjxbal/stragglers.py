"""A `while_loop` whose last few worlds finish apart from the batch under `vmap`.

Under `vmap`, `lax.while_loop` runs its body on every world of the batch until the
slowest world's test fails, keeping the finished worlds' state by a select: a batch
where a few worlds need many trips pays those trips for all. MJX's constraint solver
loop is such a loop: under a push most `hoap2` worlds converge in 2 iterations and a few
take up to 9 (docs/speed.md). Here, once at most `rows_apart(batch)` worlds are still
going, those are gathered into a batch of that many rows, which finishes the loop alone,
and scattered back. Each world takes the same trips of the same body, so (with XLA's
rows the same bits at any batch width, `mjxbal.devices.exact_arithmetic`) each world's
result is the plain loop's, bit for bit; without `vmap` it *is* the plain loop.
"""
from __future__ import annotations

from typing import Any, Callable

import jax
import jax.numpy as jnp

from mjxbal.batching import tree_where

Carry = Any
# the share of the batch that finishes apart: chosen before measuring, so that a trip of
# the stragglers' loop costs at most an eighth of a trip of the whole batch's
TAIL_SHARE = 8
SMALLEST_SPLIT = 16   # a batch of fewer worlds runs the plain batched loop


def rows_apart(batch: int) -> int:
    """How many still-going worlds finish the loop apart in a batch of `batch`; 0: none
    (a batch too small to be worth the gather)."""
    return 0 if batch < SMALLEST_SPLIT else max(2, -(-batch // TAIL_SHARE))


def while_loop(cond_fun: Callable[[Carry, Any], jax.Array],
               body_fun: Callable[[Carry, Any], Carry], init_val: Carry, operand: Any) -> Carry:
    """`lax.while_loop` of `cond_fun(carry, operand)` and `body_fun(carry, operand)` from
    `init_val`, per world; batched, its stragglers finish apart (module docstring).
    `operand` is what the loop reads and does not change (e.g. MJX's Model and Data):
    the two functions may close over no traced value (the batching rule is traced after
    the trace that made them), so everything traced they read comes through it."""
    @jax.custom_batching.custom_vmap
    def loop(carry, operand):
        return jax.lax.while_loop(lambda c: cond_fun(c, operand),
                                  lambda c: body_fun(c, operand), carry)

    @loop.def_vmap
    def batched(axis_size, in_batched, carry, operand):
        carry = _broadcast(carry, in_batched[0], axis_size)
        axes = jax.tree.map(lambda b: 0 if b else None, in_batched[1])
        going = jax.vmap(cond_fun, in_axes=(0, axes))
        trip = jax.vmap(body_fun, in_axes=(0, axes))
        apart = rows_apart(axis_size)
        carry = _batched_loop(going, trip, carry, operand, apart)
        if apart:
            carry = _finish_apart(going, trip, carry, (operand, in_batched[1]), apart,
                                  axis_size)
        return carry, jax.tree.map(lambda _: True, carry)

    return loop(init_val, operand)


def _broadcast(tree: Any, batched: Any, size: int) -> Any:
    return jax.tree.map(lambda x, b: x if b else jnp.broadcast_to(x, (size, *jnp.shape(x))),
                        tree, batched)


def _batched_loop(going, trip, carry, operand, more_than: int) -> Carry:
    """vmap's own while loop (a trip for all, the finished kept by a select) while more
    than `more_than` worlds are going."""
    def cond(c):
        return jnp.sum(going(c, operand)) > more_than

    def body(c):
        return tree_where(going(c, operand), trip(c, operand), c)

    return jax.lax.while_loop(cond, body, carry)


def _finish_apart(going, trip, carry, operand_batched, rows: int, size: int) -> Carry:
    """The (at most `rows`) worlds still going, gathered into a batch of `rows` rows
    (padded with rows that stay put), looped to the end and put back. The operand's
    unbatched leaves are left as they are."""
    operand, batched = operand_batched
    index = jnp.nonzero(going(carry, operand), size=rows, fill_value=size)[0]
    real = index < size
    take = lambda x: jnp.take(x, index, axis=0, mode="clip")  # noqa: E731
    part = jax.tree.map(take, carry)
    part_operand = jax.tree.map(lambda x, b: take(x) if b else x, operand, batched)

    def cond(c):
        return jnp.any(real & going(c, part_operand))

    def body(c):
        return tree_where(real & going(c, part_operand), trip(c, part_operand), c)

    part = jax.lax.while_loop(cond, body, part)
    return jax.tree.map(lambda x, p: x.at[index].set(p, mode="drop"), carry, part)
