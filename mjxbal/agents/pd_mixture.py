"""Imitation by a mixture of PD attractors, learned from one demonstration.

The scheme of Calinon et al. 2010 ("Learning and reproduction of gestures by
imitation"), as used by Kormushev et al. 2011 for kinesthetic teaching of a humanoid
(their eq. 1): the motion is encoded as K virtual springs that take over in turn,

    xdd_hat = sum_i h_i(t) [ K_i (mu_i - x) - kappa * xd ],

with attractor points mu_i (D,), full stiffness matrices K_i (D, D), a scalar damping
kappa and time-based mixing weights h_i(t): Gaussians in time with centres evenly
spaced over the demonstration and one width, normalised to sum to 1 at each t (time
is used directly, no decay term). x may be a hand position (D = 3) or a force
(D = 1 or 3): nothing here knows what it encodes.

Learning from samples (t, x, xd, xdd): each sample gives a target point
y = x + (xdd + kappa xd) / kP, the point a spring of nominal stiffness kP would pull
towards to produce the recorded acceleration. mu_i is the h_i-weighted mean of the
targets, Sigma_i their h_i-weighted covariance, and K_i has the eigenvectors of
Sigma_i^-1 with its eigenvalues mapped into the stiffness range (`stiffness_matrices`):
stiff where the demonstration varies little, soft where it varies much.

Everything is pure JAX: `fit` jits (config static) and vmaps over demonstrations of
the same length; `reproduce` integrates with `jax.lax.scan`.
"""
from __future__ import annotations

import dataclasses
from typing import Callable

import jax
import jax.numpy as jnp
from flax import struct


@dataclasses.dataclass(frozen=True)
class PDMixtureConfig:
    """Static hyperparameters (hashable, so `jax.jit(fit, static_argnums=0)` works)."""

    components: int = 50
    stiffness: float = 100.0        # kP, nominal stiffness (1/s^2): 10 rad/s
    stiffness_range: tuple[float, float] = (0.5, 2.0)  # [kP_min, kP_max] as multiples of kP
    width: float = 0.5              # basis standard deviation, as a fraction of the centre spacing
    # eps added to Sigma_i, relative to the mean variance of x over the demonstration: a
    # variance floor of (1 % of its spread)^2. Directions below it count as not varying
    # (stiffest). It also bounds cond(Sigma_i) by ~1e4, so float32 `eigh` keeps its small
    # eigenvalues to ~1e-3; at 1e-6 round-off moved K_i by ~1e-3 between jit and eager.
    regulariser: float = 1e-4
    damping: float | None = None    # kappa; None: 2 sqrt(kP), the nominal system critically damped
    precision_span: float = 100.0   # see `stiffness_matrices`

    def __post_init__(self):
        lo, hi = self.stiffness_range
        if not 0.0 < lo <= 1.0 <= hi:
            raise ValueError(f"stiffness_range {self.stiffness_range} must hold 1 (kP) and be > 0")
        if self.components < 1 or self.width <= 0.0 or self.precision_span <= 1.0:
            raise ValueError("need components >= 1, width > 0 and precision_span > 1")

    @property
    def kappa(self) -> float:
        """The damping used: `damping`, or 2 sqrt(kP) by default."""
        return 2.0 * self.stiffness ** 0.5 if self.damping is None else self.damping


@struct.dataclass
class PDMixture:
    """A learned model: basis centres (K,) and width (), attractors mu (K, D),
    stiffness matrices (K, D, D) and the damping kappa ()."""

    centres: jax.Array
    width: jax.Array
    mu: jax.Array
    stiffness: jax.Array
    damping: jax.Array


def weights(centres: jax.Array, width: jax.Array, t: jax.Array) -> jax.Array:
    """h_i(t) (K,): Gaussian basis functions in time, normalised to sum to 1. As a
    softmax of the log-weights, so times far from every centre do not underflow."""
    return jax.nn.softmax(-0.5 * ((t - centres) / width) ** 2)


def basis(config: PDMixtureConfig, t: jax.Array) -> tuple[jax.Array, jax.Array]:
    """Centres (K,) evenly spaced over [t_0, t_N-1] and the width (standard deviation,
    seconds) `config.width` times their spacing (the whole span for K = 1)."""
    span = t[-1] - t[0]
    centres = jnp.linspace(t[0], t[-1], config.components)
    return centres, config.width * span / max(config.components - 1, 1)


def stiffness_matrices(config: PDMixtureConfig, sigma: jax.Array) -> jax.Array:
    """K_i (K, D, D) from covariances Sigma_i (K, D, D), symmetric positive definite.

    K_i = V diag(k) V^T with V the eigenvectors of Sigma_i^-1 and k its eigenvalues
    (precisions) lam mapped in log space: precisions span orders of magnitude (along the
    path against across it) and a linear map would push all but the largest to kP_min;
    the log map spreads them and ignores the units of x. Over all components and
    directions, log lam is centred on the midpoint c of its range and scaled by the half
    range r, s = (log lam - c) / max(r, log(precision_span) / 2) in [-1, 1], and
    log k = log kP + s log(kP_max / kP) for s > 0, s log(kP / kP_min) for s < 0. So the
    stiffest direction of the model gets kP_max, the softest kP_min, and equal
    precisions give K_i = kP I exactly. Precisions spanning less than `precision_span`
    use only part of the range, so round-off in a near-isotropic model is not
    stretched to the whole range."""
    var, vecs = jnp.linalg.eigh(0.5 * (sigma + jnp.swapaxes(sigma, -1, -2)))
    log_lam = -jnp.log(var)                      # eigenvalues of Sigma^-1, same vectors
    lo, hi = log_lam.min(), log_lam.max()
    half = jnp.maximum(0.5 * (hi - lo), 0.5 * jnp.log(config.precision_span))
    s = (log_lam - 0.5 * (lo + hi)) / half
    k_lo, k_hi = config.stiffness_range
    log_k = jnp.where(s > 0, s * jnp.log(k_hi), -s * jnp.log(k_lo))
    k = config.stiffness * jnp.exp(log_k)
    stiff = jnp.einsum("kde,ke,kfe->kdf", vecs, k, vecs)
    return 0.5 * (stiff + jnp.swapaxes(stiff, -1, -2))


def fit(config: PDMixtureConfig, t: jax.Array, x: jax.Array, xd: jax.Array,
        xdd: jax.Array) -> PDMixture:
    """Learn a model from one demonstration: times t (N,), positions (or forces) x,
    their first and second derivatives xd, xdd (N, D). Jittable with `config` static,
    and vmappable over demonstrations of the same N."""
    kp, kappa = config.stiffness, config.kappa
    y = x + (xdd + kappa * xd) / kp                       # (N, D) target points
    centres, width = basis(config, t)
    h = jax.vmap(lambda ti: weights(centres, width, ti))(t)  # (N, K)
    mass = h.sum(0)                                         # (K,)
    mu = (h.T @ y) / mass[:, None]                          # (K, D)
    dev = y[None] - mu[:, None]                             # (K, N, D)
    sigma = jnp.einsum("nk,knd,kne->kde", h, dev, dev) / mass[:, None, None]
    scale = jnp.mean(jnp.var(x, axis=0)) + jnp.finfo(x.dtype).tiny
    eps = config.regulariser * scale
    sigma = sigma + eps * jnp.eye(x.shape[-1], dtype=x.dtype)
    return PDMixture(centres=centres, width=jnp.asarray(width, x.dtype), mu=mu,
                     stiffness=stiffness_matrices(config, sigma),
                     damping=jnp.asarray(kappa, x.dtype))


def acceleration(model: PDMixture, t: jax.Array, x: jax.Array, xd: jax.Array) -> jax.Array:
    """xdd_hat (D,) = sum_i h_i(t) [K_i (mu_i - x) - kappa xd], for one state x, xd (D,)."""
    h = weights(model.centres, model.width, t)
    pull = jnp.einsum("k,kde,ke->d", h, model.stiffness, model.mu - x)
    return pull - model.damping * xd  # the h_i sum to 1


Accel = Callable[[jax.Array, jax.Array, jax.Array], jax.Array]


def integrate(accel: Accel, t: jax.Array, x0: jax.Array, xd0: jax.Array
              ) -> tuple[jax.Array, jax.Array, jax.Array]:
    """x, xd, xdd (N, D) at the times t (N,) from x0, xd0 (D,) under xdd = accel(t, x, xd),
    by semi-implicit (symplectic) Euler with the samples' own steps:
    xd_n+1 = xd_n + dt xdd_n, x_n+1 = x_n + dt xd_n+1, xdd_n = accel(t_n, x_n, xd_n).
    It is what a control loop does each tick, costs one evaluation a step, and stays
    stable for a spring-damper while dt sqrt(k) < 2 (a forward Euler spring gains energy)."""
    dt = jnp.diff(t, append=t[-1:])                         # the last step is not taken

    def step(carry, tn_dt):
        x, xd = carry
        tn, h = tn_dt
        xdd = accel(tn, x, xd)
        xd_next = xd + h * xdd
        return (x + h * xd_next, xd_next), (x, xd, xdd)

    return jax.lax.scan(step, (x0, xd0), (t, dt))[1]


def reproduce(model: PDMixture, t: jax.Array, x0: jax.Array, xd0: jax.Array
              ) -> tuple[jax.Array, jax.Array, jax.Array]:
    """The model's motion x, xd, xdd (N, D) over the times t (N,) from x0, xd0 (D,)
    (usually the demonstration's start), by `integrate`."""
    return integrate(lambda tn, x, xd: acceleration(model, tn, x, xd), t, x0, xd0)


def gradient(t: jax.Array, f: jax.Array) -> jax.Array:
    """df/dt (N, ...) like `np.gradient(f, t, axis=0)`: second-order central differences
    inside (for uneven steps too), first-order one-sided at the two ends. N >= 2."""
    shape = (-1,) + (1,) * (f.ndim - 1)
    hs = (t[1:-1] - t[:-2]).reshape(shape)
    hd = (t[2:] - t[1:-1]).reshape(shape)
    inner = (hs ** 2 * f[2:] + (hd ** 2 - hs ** 2) * f[1:-1] - hd ** 2 * f[:-2]) / (hs * hd * (hs + hd))
    first = (f[1:2] - f[:1]) / (t[1] - t[0])
    last = (f[-1:] - f[-2:-1]) / (t[-1] - t[-2])
    return jnp.concatenate([first, inner, last])


def derivatives(t: jax.Array, x: jax.Array) -> tuple[jax.Array, jax.Array]:
    """xd, xdd (N, D) of recorded positions or forces x (N, D) by finite differences
    (`gradient` twice), for `fit`."""
    xd = gradient(t, x)
    return xd, gradient(t, xd)
