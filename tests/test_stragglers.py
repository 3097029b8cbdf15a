"""`stragglers.while_loop` is `lax.while_loop` world by world: under vmap (flat, nested,
an operand partly batched) every world ends where its own loop ends, bit for bit, while
the last few worlds finish in a batch of their own."""
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from mjxbal import stragglers


def _grow(x, rate):
    """Trips until x passes 100 at `rate`: from 1 trip to dozens across the worlds."""
    return (lambda c, r: c[0] < 100.0,
            lambda c, r: (c[0] * r["rate"] + 0.1, c[1] + 1),
            (x, jnp.int32(0)), {"rate": rate})


def _plain(x, rate):
    cond, body, init, operand = _grow(x, rate)
    return jax.lax.while_loop(lambda c: cond(c, operand), lambda c: body(c, operand), init)


def _ours(x, rate):
    return stragglers.while_loop(*_grow(x, rate))


def _starts(n: int, seed: int = 0):
    k1, k2 = jax.random.split(jax.random.PRNGKey(seed))
    # most worlds grow fast, a few slowly: the tail the loop finishes apart
    rates = jnp.where(jax.random.uniform(k1, (n,)) < 0.9, 2.0, 1.05)
    return jax.random.uniform(k2, (n,), minval=0.5, maxval=2.0), rates


def _equal(a, b):
    for x, y in zip(jax.tree.leaves(a), jax.tree.leaves(b), strict=True):
        np.testing.assert_array_equal(np.asarray(x), np.asarray(y))


@pytest.mark.parametrize("n", [5, 16, 64, 203])
def test_batched_worlds_end_where_their_own_loops_end(n):
    x, rates = _starts(n)
    want = jax.jit(jax.vmap(_plain))(x, rates)
    got = jax.jit(jax.vmap(_ours))(x, rates)
    _equal(got, want)
    trips = np.asarray(want[1])
    assert trips.min() < trips.max() // 4 or n < 16, trips   # the tail is real


def test_unbatched_operand_nested_vmap_and_one_world():
    x, rates = _starts(96, seed=1)
    shared = jax.vmap(_ours, (0, None))(x, rates[0])
    _equal(shared, jax.vmap(_plain, (0, None))(x, rates[0]))
    grid = jax.jit(jax.vmap(jax.vmap(_ours)))(x.reshape(4, 24), rates.reshape(4, 24))
    _equal(grid, jax.vmap(jax.vmap(_plain))(x.reshape(4, 24), rates.reshape(4, 24)))
    _equal(jax.jit(_ours)(x[0], rates[0]), _plain(x[0], rates[0]))


def test_rows_apart_grows_with_the_batch_from_its_smallest_split():
    assert stragglers.rows_apart(stragglers.SMALLEST_SPLIT - 1) == 0
    assert stragglers.rows_apart(16) == 2 and stragglers.rows_apart(256) == 32
