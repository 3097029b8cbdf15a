"""The substitution Cholesky solve (`mjxbal.linalg`) against LAPACK's and against the
exact solution, alone, under one vmap and under nested vmaps with either argument
unbatched, and the step-tracing switch that routes MJX's solves through it."""
import jax
import jax.numpy as jnp
import jax.scipy.linalg
import numpy as np
import pytest

from mjxbal import linalg


def _systems(batch: tuple[int, ...], n: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    x = rng.normal(size=batch + (n, n))
    a = x @ np.swapaxes(x, -1, -2) + n * np.eye(n)
    return a.astype(np.float32), rng.normal(size=batch + (n,)).astype(np.float32)


def _solve(a, b):
    c = jax.scipy.linalg.cho_factor(a)
    return linalg.cho_solve(c, b)


@pytest.mark.parametrize("n", [1, 3, 20])
def test_one_system_solves_exactly(n):
    a, b = _systems((), n)
    x = np.asarray(_solve(jnp.asarray(a), jnp.asarray(b)))
    np.testing.assert_allclose(a.astype(np.float64) @ x, b, rtol=1e-4, atol=1e-4)


def test_vmapped_and_nested_match_lapack_and_one_by_one():
    a, b = _systems((3, 5), 7)
    lapack = jax.vmap(jax.vmap(lambda a, b: jax.scipy.linalg.cho_solve(
        jax.scipy.linalg.cho_factor(a), b)))(a, b)
    nested = jax.jit(jax.vmap(jax.vmap(_solve)))(a, b)
    alone = np.stack([[np.asarray(_solve(a[i, j], b[i, j])) for j in range(5)] for i in range(3)])
    np.testing.assert_allclose(nested, lapack, rtol=2e-5, atol=2e-5)
    np.testing.assert_allclose(nested, alone, rtol=2e-5, atol=2e-5)


def test_unbatched_factor_or_right_hand_side():
    a, b = _systems((4,), 6)
    one_matrix = jax.vmap(lambda b: _solve(jnp.asarray(a[0]), b))(b)
    one_rhs = jax.vmap(lambda a: _solve(a, jnp.asarray(b[0])))(a)
    for i in range(4):
        np.testing.assert_allclose(a[0] @ np.asarray(one_matrix[i]), b[i], rtol=1e-4, atol=1e-4)
        np.testing.assert_allclose(a[i] @ np.asarray(one_rhs[i]), b[0], rtol=1e-4, atol=1e-4)


def test_lower_factor_and_matrix_right_hand_side():
    a, b = _systems((), 5)
    lower = jax.scipy.linalg.cho_factor(a, lower=True)
    x = linalg.cho_solve(lower, jnp.asarray(b))
    np.testing.assert_allclose(a @ np.asarray(x), b, rtol=1e-4, atol=1e-4)
    many = linalg.cho_solve(lower, jnp.asarray(np.stack([b, 2 * b], 1)))   # LAPACK's path
    np.testing.assert_allclose(a @ np.asarray(many), np.stack([b, 2 * b], 1), rtol=1e-4, atol=1e-4)


def test_switch_routes_and_restores_even_nested():
    lapack = jax.scipy.linalg.cho_solve
    with linalg.substitution_solves():
        assert jax.scipy.linalg.cho_solve is linalg.cho_solve
        with linalg.substitution_solves():
            pass
        assert jax.scipy.linalg.cho_solve is linalg.cho_solve
    assert jax.scipy.linalg.cho_solve is lapack
