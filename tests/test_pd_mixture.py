"""The PD-attractor mixture against known answers: a single PD system is learned back
exactly, a figure eight is reproduced closely with many components (and not with
three), the stiffness follows the demonstration's spread, and fitting vmaps."""
import functools

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from mjxbal.agents import pd_mixture as pm


def figure_eight(t: jax.Array, period: float = 20.0) -> jax.Array:
    """A smooth 3-D figure eight (metres) with one loop per `period` seconds."""
    w = 2 * jnp.pi / period
    return jnp.stack([0.3 * jnp.sin(w * t), 0.15 * jnp.sin(2 * w * t), 0.1 * jnp.cos(w * t)], -1)


def analytic(f, t):
    """f(t), f'(t), f''(t) (N, D) by automatic differentiation."""
    return f(t), jax.vmap(jax.jacfwd(f))(t), jax.vmap(jax.jacfwd(jax.jacfwd(f)))(t)


def rms_error(a, b):
    return float(jnp.sqrt(jnp.mean(jnp.sum((a - b) ** 2, -1))))


def extent(x):
    return float(jnp.linalg.norm(x.max(0) - x.min(0)))


def test_a_single_pd_system_is_learned_back_exactly():
    """A demonstration made by xdd = kP (g - x) - kappa xd: every target point is g, so
    every mu_i is g, every K_i is kP I, and the model replays the demonstration."""
    cfg = pm.PDMixtureConfig(components=20)
    kp, kappa = cfg.stiffness, cfg.kappa
    goal = jnp.array([0.3, -0.2, 0.5])
    t = jnp.linspace(0.0, 4.0, 200)
    x, xd, xdd = pm.integrate(lambda _, x, xd: kp * (goal - x) - kappa * xd, t,
                              jnp.zeros(3), jnp.array([0.1, 0.0, -0.2]))
    model = pm.fit(cfg, t, x, xd, xdd)
    assert float(jnp.abs(model.mu - goal).max()) <= 1e-4 * float(jnp.linalg.norm(goal))
    np.testing.assert_allclose(model.stiffness, jnp.broadcast_to(kp * jnp.eye(3), (20, 3, 3)),
                               atol=1e-4 * kp)
    assert float(model.damping) == pytest.approx(2 * kp ** 0.5)
    xr, xdr, xddr = pm.reproduce(model, t, x[0], xd[0])
    np.testing.assert_allclose(xr, x, atol=1e-5)
    np.testing.assert_allclose(xdr, xd, atol=1e-4)
    np.testing.assert_allclose(xddr, xdd, atol=1e-2)  # kP (g - x) with |g - x| ~ 1: 1e-4 relative


def test_figure_eight_is_reproduced_with_many_components_and_not_with_three():
    t = jnp.linspace(0.0, 20.0, 500)
    x, xd, xdd = analytic(figure_eight, t)
    errors = {}
    for k in (50, 3):
        model = pm.fit(pm.PDMixtureConfig(components=k), t, x, xd, xdd)
        xr, _, _ = pm.reproduce(model, t, x[0], xd[0])
        errors[k] = rms_error(xr, x) / extent(x)
    assert errors[50] < 0.05, errors   # measured 2.0 % (0.4 % with every K_i = kP)
    assert errors[3] > 0.15, errors    # measured 25 %
    assert errors[3] > 5 * errors[50], errors


def test_stiffness_is_spd_in_range_and_stiffest_where_the_demonstration_varies_least():
    """Targets (xd = xdd = 0, so y = x) oscillate along u = (1, 1, 0)/sqrt 2 in the first
    half and along z in the second: the first component must be softest along u and
    stiffest along (1, -1, 0)/sqrt 2, the last softest along z."""
    cfg = pm.PDMixtureConfig(components=5)
    t = jnp.linspace(0.0, 10.0, 400)
    u = jnp.array([1.0, 1.0, 0.0]) / jnp.sqrt(2.0)
    z = jnp.array([0.0, 0.0, 1.0])
    wave = 0.1 * jnp.sin(2 * jnp.pi * t)[:, None]
    x = jnp.where((t < 5.0)[:, None], wave * u, wave * z) + jnp.array([0.2, 0.0, 0.4])
    model = pm.fit(cfg, t, x, jnp.zeros_like(x), jnp.zeros_like(x))
    stiff = model.stiffness
    np.testing.assert_array_equal(stiff, jnp.swapaxes(stiff, 1, 2))
    k, vecs = jnp.linalg.eigh(stiff)                       # ascending: softest first
    lo, hi = (r * cfg.stiffness for r in cfg.stiffness_range)
    assert float(k.min()) > 0.999 * lo and float(k.max()) < 1.001 * hi
    assert float(k.min()) == pytest.approx(lo, rel=1e-3) and float(k.max()) == pytest.approx(hi, rel=1e-3)
    assert abs(float(vecs[0, :, 0] @ u)) > 0.999
    assert abs(float(vecs[0, :, 2] @ jnp.array([1.0, -1.0, 0.0]))) / jnp.sqrt(2.0) > 0.999
    assert abs(float(vecs[-1, :, 0] @ z)) > 0.999
    assert float(u @ stiff[0] @ u) < float(z @ stiff[0] @ z) < hi


def test_vmapped_and_jitted_fits_equal_separate_fits():
    cfg = pm.PDMixtureConfig(components=10)
    t = jnp.linspace(0.0, 10.0, 120)
    demos = [analytic(functools.partial(figure_eight, period=p), t) for p in (10.0, 7.0)]
    demos[1] = tuple(1.5 * a + (0.1 if i == 0 else 0.0) for i, a in enumerate(demos[1]))
    batched = jax.vmap(functools.partial(pm.fit, cfg))(
        jnp.stack([t, t]), *(jnp.stack(parts) for parts in zip(*demos, strict=True)))
    jitted = jax.jit(pm.fit, static_argnums=0)
    close = lambda a, b: np.testing.assert_allclose(a, b, rtol=1e-4, atol=1e-6 * float(jnp.abs(b).max()))
    for i, demo in enumerate(demos):
        alone = pm.fit(cfg, t, *demo)
        for got in (jax.tree.map(lambda a, i=i: a[i], batched), jitted(cfg, t, *demo)):
            jax.tree.map(close, got, alone)
    assert not np.allclose(batched.mu[0], batched.mu[1])


def test_a_one_dimensional_force_profile_from_recorded_samples():
    """A 1-D force (N): derivatives by finite differences, as from a sensor log."""
    t = jnp.linspace(0.0, 10.0, 300)
    force = (5.0 + 3.0 * jnp.sin(2 * jnp.pi * t / 5.0) * jnp.exp(-((t - 5.0) ** 2) / 8.0))[:, None]
    fd, fdd = pm.derivatives(t, force)
    model = pm.fit(pm.PDMixtureConfig(components=30), t, force, fd, fdd)
    assert model.mu.shape == (30, 1) and model.stiffness.shape == (30, 1, 1)
    fr, _, _ = pm.reproduce(model, t, force[0], fd[0])
    assert fr.shape == (300, 1)
    assert rms_error(fr, force) < 0.05 * extent(force)  # measured 4.1 % (1.5 % with K_i = kP)


def test_integrator_is_semi_implicit_euler():
    """Under a constant acceleration a, semi-implicit Euler gives xd_n = v0 + n dt a and
    x_n = x0 + n dt v0 + n (n + 1) / 2 dt^2 a (the new velocity moves the position)."""
    t = jnp.linspace(0.0, 1.0, 51)
    a, x0, v0 = jnp.array([2.0, -1.0]), jnp.array([0.5, 0.0]), jnp.array([0.0, 1.0])
    x, xd, xdd = pm.integrate(lambda *_: a, t, x0, v0)
    n, dt = np.arange(51)[:, None], 0.02
    np.testing.assert_allclose(xd, v0 + n * dt * a, atol=1e-5)
    np.testing.assert_allclose(x, x0 + n * dt * v0 + n * (n + 1) / 2 * dt ** 2 * a, atol=1e-5)
    np.testing.assert_array_equal(xdd, jnp.broadcast_to(a, (51, 2)))


def test_derivatives_match_numpy_gradient_on_uneven_steps():
    t = np.cumsum(np.random.default_rng(0).uniform(0.01, 0.03, 50))
    x = np.stack([np.sin(3 * t), t ** 3], -1)
    xd, xdd = pm.derivatives(jnp.asarray(t), jnp.asarray(x))
    np.testing.assert_allclose(xd, np.gradient(x, t, axis=0), rtol=1e-4, atol=1e-4)
    np.testing.assert_allclose(xdd, np.gradient(np.gradient(x, t, axis=0), t, axis=0), rtol=1e-3, atol=1e-2)


def test_weights_sum_to_one_and_peak_at_their_centre():
    cfg = pm.PDMixtureConfig(components=7)
    centres, width = pm.basis(cfg, jnp.linspace(0.0, 3.0, 10))
    h = jax.vmap(lambda ti: pm.weights(centres, width, ti))(centres)
    np.testing.assert_allclose(h.sum(1), 1.0, rtol=1e-6)
    np.testing.assert_array_equal(h.argmax(1), np.arange(7))
    with pytest.raises(ValueError):
        pm.PDMixtureConfig(stiffness_range=(1.5, 2.0))  # kP itself must be in the range
