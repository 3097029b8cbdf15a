"""`chunked_vmap`: same answer as vmap, whatever the chunk size."""
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from mjxbal.batching import chunked_vmap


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
