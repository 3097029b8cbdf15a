"""One way to run a function over a big batch: rows sharded over the JAX devices,
and on each device `lax.map` over vmapped chunks.

A single huge vmap of an MJX step is slow on the CPU and, with jaxlib 0.10.0-0.10.2,
can deadlock (batched LAPACK waits on the thread pool it runs in; jax#36927). Chunks
keep memory bounded and the per-call batch moderate. Rows are independent: on one
device a row's values do not depend on the chunk size (bitwise, with XLA compiling
without fused multiply-adds: `devices.exact_arithmetic`). A program split over several
devices is compiled apart and may round differently, which a learner can turn into
another trajectory (seen on darwin's hip learners: one row in six parted after ~150
control steps), so across device counts evaluation outcomes are equal and learned ones
are equal where no learner's state flips on round-off.
"""
from __future__ import annotations

from typing import Any, Callable

import jax
import jax.numpy as jnp
import numpy as np

from mjxbal import devices as _devices

DEFAULT_CHUNK = 256


def stack_trees(trees: list[Any]) -> Any:
    """Equal-shaped pytrees (one per row) stacked into one with a leading row axis."""
    return jax.tree.map(lambda *x: jnp.stack(x), *trees)


def chunked_vmap(fn: Callable[..., Any], chunk_size: int = DEFAULT_CHUNK) -> Callable[..., Any]:
    """Like `jax.vmap(fn)` over the leading axis of every argument, computed
    `chunk_size` rows at a time. The batch is padded up to a whole number of chunks
    (see `pad_rows`) and the padding is dropped from the result."""
    return chunked_batch(jax.vmap(fn), chunk_size)


def chunked_batch(block: Callable[..., Any], chunk_size: int = DEFAULT_CHUNK
                  ) -> Callable[..., Any]:
    """`block`, a function of a batch (every argument with a leading row axis, rows
    independent), computed `chunk_size` rows at a time (`lax.map` over the chunks)."""
    if chunk_size < 1:
        raise ValueError("chunk_size must be >= 1")

    def run(*args):
        leaves = jax.tree.leaves(args)
        n = leaves[0].shape[0]
        size = min(chunk_size, n)
        n_chunks = -(-n // size)
        padded = pad_rows(args, n_chunks * size)

        def split(x):
            return x.reshape((n_chunks, size) + x.shape[1:])

        out = jax.lax.map(lambda a: block(*a), jax.tree.map(split, padded))
        return jax.tree.map(lambda y: y.reshape((n_chunks * size,) + y.shape[2:])[:n], out)

    return run


def pad_rows(tree: Any, size: int) -> Any:
    """Every leaf of `tree` padded along its leading axis to `size` rows by repeating
    its last row: rows that are computed, then dropped, so that every block of a batch
    has one shape and one compiled program serves them all."""
    n = jax.tree.leaves(tree)[0].shape[0]
    if n == size:
        return tree
    return jax.tree.map(lambda x: jnp.concatenate([x, jnp.repeat(x[-1:], size - n, 0)]), tree)


def tree_where(cond: jax.Array, a: Any, b: Any) -> Any:
    """`jnp.where(cond, a, b)` leaf by leaf over two pytrees of one structure. `cond`
    may be a scalar or carry the leading batch axes of the leaves (e.g. (B,) for
    batched states): it is broadcast from the left."""
    cond = jnp.asarray(cond)

    def pick(x, y):
        return jnp.where(cond.reshape(cond.shape + (1,) * (x.ndim - cond.ndim)), x, y)
    return jax.tree.map(pick, a, b)


def tied(tree: Any, probe: Any) -> Any:
    """`tree`, value for value, but every leaf made to depend on every leaf of `probe`
    (through a select whose condition is always false). Under `vmap`, a scan whose carry
    starts partly unbatched (a zero return, a step counter, a state all worlds share)
    and turns batched after one step is batched twice over to find its fixpoint, and
    nested scans and vmaps multiply that: tying the initial carry to everything it will
    depend on makes it batched from the start, and tracing the sweep's rollout several
    times faster. Costs a few scalar operations once per call."""
    def number(x: Any) -> jax.Array:
        x = jnp.asarray(x)
        if jnp.issubdtype(x.dtype, jax.dtypes.prng_key):   # a typed key: its raw bits
            x = jax.random.key_data(x)
        return jnp.sum(x.astype(jnp.float32))

    total = sum(number(x) for x in jax.tree.leaves(probe))
    never = jnp.isnan(total) & ~jnp.isnan(total)

    def tie(x: Any) -> Any:
        if jnp.size(x) == 0:   # `jnp.where` hands an empty array back untouched, unbatched
            return jax.lax.select(jnp.broadcast_to(never, jnp.shape(x)), x, x)
        return jnp.where(never, x, x)
    return jax.tree.map(tie, tree)


def device_mesh(n_dev: int) -> Any:
    """The first `n_dev` devices as a 1-D mesh whose axis, "rows", splits the batch."""
    from jax.sharding import Mesh

    return Mesh(np.array(jax.devices()[:n_dev]), ("rows",))


def sharded_vmap(fn: Callable[..., Any], chunk_size: int = DEFAULT_CHUNK,
                 devices: int = 0) -> Callable[..., Any]:
    """Like `jax.vmap(fn)` over the leading axis of every argument, with the rows split
    evenly over `devices` JAX devices (0: all) and each device's share computed by
    `chunked_vmap(fn, chunk_size)`. Use it inside `jax.jit`; the batch is padded to a
    multiple of the device count. With one device it is `chunked_vmap`."""
    return sharded_batch(jax.vmap(fn), chunk_size, devices)


def sharded_batch(block: Callable[..., Any], chunk_size: int = DEFAULT_CHUNK,
                  devices: int = 0) -> Callable[..., Any]:
    """`sharded_vmap` for `block`, a function of a batch of independent rows."""
    n_dev = _devices.resolve(devices)
    per_device = chunked_batch(block, chunk_size)
    if n_dev == 1:
        return per_device
    from jax.sharding import PartitionSpec

    sharded = jax.shard_map(per_device, mesh=device_mesh(n_dev), in_specs=PartitionSpec("rows"),
                            out_specs=PartitionSpec("rows"), check_vma=False)

    def run(*args):
        n = jax.tree.leaves(args)[0].shape[0]
        out = sharded(*pad_rows(args, n + (-n % n_dev)))
        return jax.tree.map(lambda y: y[:n], out)

    return run


def on_every_device(fn: Callable[..., Any], devices: int = 0) -> Callable[..., Any]:
    """`fn` computed whole, on every one of `devices` JAX devices, from replicated
    arguments (inside `jax.jit`). Left to itself, XLA's partitioner may split a
    reduction or a scatter by rows over the devices and then all-reduce the partial
    results: for the Q-table update that was an all-reduce of a table-sized buffer per
    control step, and sums in another order than on one device. With one device it is
    `fn`."""
    n_dev = _devices.resolve(devices)
    if n_dev == 1:
        return fn
    from jax.sharding import PartitionSpec

    return jax.shard_map(fn, mesh=device_mesh(n_dev), in_specs=PartitionSpec(),
                         out_specs=PartitionSpec(), check_vma=False)
