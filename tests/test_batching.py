"""`chunked_vmap`: same answer as vmap, whatever the chunk size."""
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from mjxbal.batching import chunked_vmap, tied


@pytest.mark.parametrize("chunk", [1, 3, 7, 64])
def test_chunked_vmap_equals_vmap(chunk):
    f = lambda x, y: {"s": jnp.sin(x).sum() + y, "v": x * y}  # noqa: E731
    x = jnp.arange(40.0).reshape(10, 4)
    y = jnp.linspace(0, 1, 10)
    want = jax.vmap(f)(x, y)
    got = jax.jit(chunked_vmap(f, chunk))(x, y)
    for k in want:
        np.testing.assert_array_equal(np.asarray(got[k]), np.asarray(want[k]))


def test_chunk_size_must_be_positive():
    with pytest.raises(ValueError):
        chunked_vmap(lambda x: x, 0)


def test_a_tied_carry_is_batched_from_the_start_empty_leaves_included():
    """`tied` changes no value, and under vmap with a batched probe every leaf comes out
    batched: a scalar flag, a zero-size array (which `jnp.where` would hand back
    untouched) and a shared state alike, so a scan starting from it is batched once."""
    tree = {"flag": jnp.zeros((), bool), "empty": jnp.zeros((0, 3)), "q": jnp.arange(3.0)}
    same = tied(tree, jnp.ones(2))
    for k in tree:
        np.testing.assert_array_equal(same[k], tree[k])
    for k in tree:
        with pytest.raises(ValueError):   # batched: cannot leave the vmap unmapped
            jax.vmap(lambda p, k=k: tied(tree, p)[k], out_axes=None)(jnp.ones((4, 2)))
    jax.vmap(lambda p: tree["empty"], out_axes=None)(jnp.ones((4, 2)))   # untied: unbatched
