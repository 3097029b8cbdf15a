"""The learned dynamics model and the gradient controller on known answers: the LSTM
fits a known linear system; normalised gradient steps drive a known model's prediction
to the reference, and stay within the input bounds when it cannot be reached."""
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from mjxbal.agents import dynamics, gradient_control

pytestmark = pytest.mark.timeout(300)

A = jnp.array([[1.0, 0.05], [-0.2, 0.95]])   # a damped spring, dt 0.05
B = jnp.array([[0.0], [0.05]])


def linear_sequences(key, n=64, steps=40):
    k_x, k_u = jax.random.split(key)
    u = jax.random.uniform(k_u, (n, steps, 1), minval=-1.0, maxval=1.0)
    x0 = jax.random.normal(k_x, (n, 2))

    def roll(x0, us):
        def body(x, ut):
            nxt = A @ x + B @ ut
            return nxt, nxt
        return jnp.concatenate([x0[None], jax.lax.scan(body, x0, us)[1]])

    return jax.vmap(roll)(x0, u), u


@pytest.fixture(scope="module")
def fitted():
    x, u = linear_sequences(jax.random.key(0))
    config = dynamics.DynamicsConfig(units=32, steps=800, batch=16, learning_rate=1e-2)
    model, losses = jax.jit(lambda x, u: dynamics.fit(config, x, u, jax.random.key(1)))(x, u)
    return model, np.asarray(losses)


def test_lstm_fits_a_known_linear_system(fitted):
    model, losses = fitted
    assert losses[-50:].mean() < 0.05 * losses[:10].mean(), (losses[:10].mean(), losses[-50:].mean())
    x, u = linear_sequences(jax.random.key(7), n=16)          # held-out sequences
    pred = jax.vmap(lambda xs, us: dynamics.one_step(model, xs, us))(x, u)
    change = np.asarray(jnp.diff(x, axis=1)).std()
    one_step_error = float(np.sqrt(((np.asarray(pred) - np.asarray(x[:, 1:])) ** 2).mean()))
    # measured here: 0.045 of the typical one-step change; 10 steps ahead, open loop,
    # at most 0.14 off states of up to 3.7
    assert one_step_error < 0.15 * change, (one_step_error, change)
    ahead = jax.vmap(lambda xs, us: dynamics.forecast(model, xs[0], us[:10]))(x, u)
    drift = float(np.abs(np.asarray(ahead) - np.asarray(x[:, 1:11])).max())
    assert drift < 0.1 * float(np.abs(np.asarray(x)).max()), drift


def test_gradient_steps_reach_the_reference_within_bounds():
    x = jnp.array([0.3, -0.2])
    Bm = jnp.array([[1.0, 0.5], [0.0, 2.0]])
    model = lambda u: x + Bm @ u  # noqa: E731
    u_star = jnp.array([0.4, -0.3])
    control = gradient_control.GradientControl(step=0.01, iterations=400,
                                               u_min=-jnp.ones(2), u_max=jnp.ones(2))
    u = jax.jit(lambda u0: gradient_control.optimise(control, model, u0, model(u_star)))(jnp.zeros(2))
    # normalised steps settle within about one step of the optimum
    np.testing.assert_allclose(u, u_star, atol=0.03)
    far = model(jnp.array([5.0, 5.0]))  # needs u beyond the bounds
    u = gradient_control.optimise(control, model, jnp.zeros(2), far)
    assert (np.asarray(u) <= 1.0).all() and float(u.max()) == pytest.approx(1.0)
