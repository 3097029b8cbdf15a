"""A uniform replay memory as a pure-JAX ring buffer over a pytree of rows.

The project's own rather than brax's `UniformSamplingQueue`: brax's is reachable only
through its private flattening, and its insert rolls the whole memory once full (under
vmap its `lax.cond` becomes a select, so the O(capacity) roll runs on every insert).
Here an insert overwrites the oldest slot, O(row); sampling draws indices uniformly
from the rows held, with the same key discipline as brax's sampler (split the memory's
key, then `randint` over [0, size)), so a learner trained on either draws the same
batches. Jit-, vmap- and scan-able; nothing branches in Python on a traced value."""
from __future__ import annotations

from typing import Any

import jax
import jax.numpy as jnp
from flax import struct


@struct.dataclass
class Replay:
    """The memory: `rows` (a pytree of [capacity, ...] arrays), how many rows were ever
    inserted, and the sampler's key."""

    rows: Any
    inserted: jax.Array   # int32: total inserts; the next goes to inserted % capacity
    key: jax.Array

    @property
    def capacity(self) -> int:
        return jax.tree.leaves(self.rows)[0].shape[0]


def init(capacity: int, example_row: Any, key: jax.Array) -> Replay:
    """An empty memory for `capacity` rows shaped and typed like `example_row`."""
    if capacity < 1:
        raise ValueError(f"a replay memory needs a positive capacity, got {capacity}")
    rows = jax.tree.map(lambda x: jnp.zeros((capacity,) + jnp.shape(x), jnp.asarray(x).dtype),
                        example_row)
    return Replay(rows=rows, inserted=jnp.zeros((), jnp.int32), key=key)


def size(memory: Replay) -> jax.Array:
    """Rows held: the inserts so far, at most the capacity."""
    return jnp.minimum(memory.inserted, memory.capacity)


def add(memory: Replay, row: Any) -> Replay:
    """`memory` with `row` written over its oldest slot (or the next free one)."""
    slot = memory.inserted % memory.capacity
    rows = jax.tree.map(
        lambda buf, x: jax.lax.dynamic_update_index_in_dim(buf, jnp.asarray(x, buf.dtype),
                                                           slot, 0),
        memory.rows, row)
    return memory.replace(rows=rows, inserted=memory.inserted + 1)


def sample(memory: Replay, batch_size: int) -> tuple[Replay, Any]:
    """A batch of `batch_size` rows drawn uniformly, with replacement, from those held,
    and the memory with its key advanced. From an empty memory the rows are zeros."""
    key, draw = jax.random.split(memory.key)
    idx = jax.random.randint(draw, (batch_size,), minval=0, maxval=size(memory))
    batch = jax.tree.map(lambda buf: jnp.take(buf, idx, axis=0, mode="wrap"), memory.rows)
    return memory.replace(key=key), batch
