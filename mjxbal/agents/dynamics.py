"""A learned dynamics model x_{t+1} = f(x_t, u_t) as an LSTM (flax), fitted with optax
on recorded sequences, and stepped one prediction at a time for control (the arm
paper's whiteboard controller, section V-B, learns one from demonstrations).

Inputs and outputs are standardised with the training data's mean and spread, which
the model keeps (`Normaliser`), so that joint angles, torques and forces of very
different sizes weigh alike. The network predicts the standardised change of the state,
x_{t+1} - x_t; a sequence is fed with the true states (teacher forcing) when fitting,
and with its own predictions for a multi-step forecast. It knows no robot."""
from __future__ import annotations

import dataclasses
from typing import Any

import flax.linen as nn
import jax
import jax.numpy as jnp
import optax
from flax import struct


@struct.dataclass
class Normaliser:
    """Mean and spread of the states, the inputs and the state changes."""

    x_mean: jax.Array
    x_std: jax.Array
    u_mean: jax.Array
    u_std: jax.Array
    dx_std: jax.Array

    @classmethod
    def fit(cls, x: jax.Array, u: jax.Array) -> "Normaliser":
        """From sequences x (..., T + 1, nx) and u (..., T, nu)."""
        spread = lambda a: jnp.maximum(a.reshape(-1, a.shape[-1]).std(0), 1e-6)  # noqa: E731
        mean = lambda a: a.reshape(-1, a.shape[-1]).mean(0)  # noqa: E731
        return cls(mean(x), spread(x), mean(u), spread(u), spread(jnp.diff(x, axis=-2)))


@dataclasses.dataclass(frozen=True)
class DynamicsConfig:
    units: int = 128            # the paper's LSTM size
    learning_rate: float = 3e-3
    steps: int = 2000           # Adam steps
    batch: int = 32             # sequences per step
    window: int = 0             # steps per training window cut from a sequence (0: whole)


class _Net(nn.Module):
    units: int
    state_size: int

    @nn.compact
    def __call__(self, carry: Any, inputs: jax.Array) -> tuple[Any, jax.Array]:
        carry, h = nn.OptimizedLSTMCell(self.units, name="lstm")(carry, inputs)
        return carry, nn.Dense(self.state_size, name="out")(h)


@struct.dataclass
class Dynamics:
    """A fitted model: weights, normaliser and sizes (static)."""

    params: Any
    norm: Normaliser
    units: int = struct.field(pytree_node=False)
    state_size: int = struct.field(pytree_node=False)


def _net(model: Dynamics) -> _Net:
    return _Net(model.units, model.state_size)


def initial_carry(model: Dynamics) -> Any:
    """The LSTM's memory before the first step."""
    zeros = jnp.zeros(model.units, jnp.float32)
    return (zeros, zeros)


def predict(model: Dynamics, carry: Any, x: jax.Array, u: jax.Array) -> tuple[Any, jax.Array]:
    """One step: the new memory and the predicted x_{t+1} (unstandardised)."""
    n = model.norm
    inputs = jnp.concatenate([(x - n.x_mean) / n.x_std, (u - n.u_mean) / n.u_std])
    carry, dx = _net(model).apply(model.params, carry, inputs)
    return carry, x + dx * n.dx_std


def forecast(model: Dynamics, x0: jax.Array, u: jax.Array) -> jax.Array:
    """Open-loop prediction of x_1 .. x_T from x_0 and inputs u (T, nu)."""
    def body(c, ut):
        carry, x = c
        carry, nxt = predict(model, carry, x, ut)
        return (carry, nxt), nxt

    return jax.lax.scan(body, (initial_carry(model), x0), u)[1]


def one_step(model: Dynamics, x: jax.Array, u: jax.Array) -> jax.Array:
    """Teacher-forced predictions of x_1 .. x_T from the true x_0 .. x_{T-1} (T + 1, nx)."""
    def body(carry, xu):
        return predict(model, carry, *xu)

    return jax.lax.scan(body, initial_carry(model), (x[:-1], u))[1]


def _loss(model: Dynamics, x: jax.Array, u: jax.Array) -> jax.Array:
    """Mean squared standardised one-step error over a batch of sequences."""
    pred = jax.vmap(lambda xs, us: one_step(model, xs, us))(x, u)
    return (((pred - x[:, 1:]) / model.norm.dx_std) ** 2).mean()


def fit(config: DynamicsConfig, x: jax.Array, u: jax.Array, key: jax.Array
        ) -> tuple[Dynamics, jax.Array]:
    """Fit a model to sequences x (N, T + 1, nx), u (N, T, nu) with Adam on random
    batches of sequences (or of windows cut from them); returns the model and the loss
    per step. The LSTM starts each window from an empty memory. Jittable."""
    nx = x.shape[-1]
    net = _Net(config.units, nx)
    k_init, k_batches = jax.random.split(key)
    carry0 = (jnp.zeros(config.units), jnp.zeros(config.units))
    params = net.init(k_init, carry0, jnp.zeros(nx + u.shape[-1]))
    model = Dynamics(params=params, norm=Normaliser.fit(x, u), units=config.units, state_size=nx)
    opt = optax.adam(config.learning_rate)

    length = config.window or u.shape[1]

    def batch(k):
        """`config.batch` random windows of `length` steps (whole sequences by default)."""
        k_rows, k_start = jax.random.split(k)
        rows = jax.random.randint(k_rows, (config.batch,), 0, x.shape[0])
        starts = jax.random.randint(k_start, (config.batch,), 0, u.shape[1] - length + 1)
        cut = lambda a, r, s0, n: jax.lax.dynamic_slice_in_dim(a[r], s0, n)  # noqa: E731
        return (jax.vmap(lambda r, s0: cut(x, r, s0, length + 1))(rows, starts),
                jax.vmap(lambda r, s0: cut(u, r, s0, length))(rows, starts))

    def step(c, k):
        params, opt_state = c
        xb, ub = batch(k)
        loss, grads = jax.value_and_grad(lambda p: _loss(model.replace(params=p), xb, ub))(params)
        updates, opt_state = opt.update(grads, opt_state, params)
        return (optax.apply_updates(params, updates), opt_state), loss

    (params, _), losses = jax.lax.scan(step, (params, opt.init(params)),
                                       jax.random.split(k_batches, config.steps))
    return model.replace(params=params), losses
