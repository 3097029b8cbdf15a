"""One way to run a function over a big batch: `lax.map` over vmapped chunks.

A single huge vmap of an MJX step is slow on the CPU and, with jaxlib 0.10.0-0.10.2,
can deadlock (batched LAPACK waits on the thread pool it runs in; jax#36927). Chunks
keep memory bounded and the per-call batch moderate; rows are independent, so the
result does not depend on the chunk size.
"""
from __future__ import annotations

from typing import Any, Callable

import jax
import jax.numpy as jnp

DEFAULT_CHUNK = 256


def chunked_vmap(fn: Callable[..., Any], chunk_size: int = DEFAULT_CHUNK) -> Callable[..., Any]:
    """Like `jax.vmap(fn)` over the leading axis of every argument, computed
    `chunk_size` rows at a time. The batch is padded up to a whole number of chunks
    (by repeating row 0) and the padding is dropped from the result."""
    if chunk_size < 1:
        raise ValueError("chunk_size must be >= 1")

    def run(*args):
        leaves = jax.tree.leaves(args)
        n = leaves[0].shape[0]
        size = min(chunk_size, n)
        n_chunks = -(-n // size)
        pad = n_chunks * size - n

        def split(x):
            if pad:
                x = jnp.concatenate([x, jnp.repeat(x[:1], pad, axis=0)])
            return x.reshape((n_chunks, size) + x.shape[1:])

        out = jax.lax.map(lambda a: jax.vmap(fn)(*a), jax.tree.map(split, args))
        return jax.tree.map(lambda y: y.reshape((n_chunks * size,) + y.shape[2:])[:n], out)

    return run
