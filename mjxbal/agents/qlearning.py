"""Tabular Q-learning as pure JAX functions over a (num_states, num_actions) array.

It knows nothing of robots: states are integer indices (see `Discretiser`), actions
integers, rewards floats. Defaults are the ARS paper's (alpha 0.1, gamma 0.9).
"""
from __future__ import annotations

import jax
import jax.numpy as jnp
from flax import struct


@struct.dataclass
class QLearningConfig:
    """Hyperparameters; pytree fields, so a grid of them can be vmapped."""

    alpha: float = 0.1
    gamma: float = 0.9
    epsilon: float = 0.1


def init(num_states: int, num_actions: int, value: float = 0.0) -> jax.Array:
    """A Q-table filled with `value`. With equal entries, the greedy action is action 0
    wherever nothing has been learned (`argmax` returns the first maximum), so an env's
    action 0 should be its "do nothing" action.

    A pessimistic `value` (the worst return an episode can give) makes the greedy
    policy leave action 0 only where another action has been tried and found better;
    with 0 and negative rewards, untried actions look best instead."""
    return jnp.full((num_states, num_actions), value, jnp.float32)


def init_uniform(key: jax.Array, num_states: int, num_actions: int, low: float = 0.0,
                 high: float = 1.0) -> jax.Array:
    """A Q-table of independent U(low, high) entries (the Silva et al. slope paper's
    U(0, 1)): random ties make the first greedy choices differ from state to state."""
    return jax.random.uniform(key, (num_states, num_actions), jnp.float32, low, high)


def greedy(q: jax.Array, state: jax.Array) -> jax.Array:
    """argmax_a Q(s, a); ties go to the lowest action index."""
    return jnp.argmax(q[state], axis=-1).astype(jnp.int32)


def explore(greedy_action: jax.Array, num_actions: int, key: jax.Array,
            epsilon: jax.Array) -> jax.Array:
    """epsilon-greedy around a greedy action: a uniform random action with
    probability epsilon."""
    k_explore, k_action = jax.random.split(key)
    random_action = jax.random.randint(k_action, (), 0, num_actions)
    return jnp.where(jax.random.uniform(k_explore) < epsilon, random_action,
                     greedy_action).astype(jnp.int32)


def act(q: jax.Array, state: jax.Array, key: jax.Array, epsilon: jax.Array) -> jax.Array:
    """epsilon-greedy action for one state index (vmap for a batch)."""
    return explore(greedy(q, state), q.shape[-1], key, epsilon)


def td_error(q: jax.Array, state: jax.Array, action: jax.Array, reward: jax.Array,
             next_state: jax.Array, terminal: jax.Array, gamma: jax.Array) -> jax.Array:
    """R + gamma * max_a' Q(s', a') - Q(s, a); no bootstrap from a terminal state."""
    target = reward + gamma * (1.0 - terminal) * q[next_state].max(-1)
    return target - q[state, action]


def cell_counts(cell: jax.Array, weight: jax.Array) -> jax.Array:
    """For each transition i, the summed `weight` of the transitions j in the batch with
    `cell[j] == cell[i]` (itself included). By sorting, O(B log B): a table-sized
    scatter buffer would be as large as the table, which may be vmapped over many grid
    cells, and a pairwise B x B comparison grows with the square of the batch. Exact for
    0/1 weights (integer sums below 2**24)."""
    order = jnp.argsort(cell)
    ordered = cell[order]
    summed = jnp.concatenate([jnp.zeros(1, weight.dtype), jnp.cumsum(weight[order])])
    lo = jnp.searchsorted(ordered, cell, side="left")
    hi = jnp.searchsorted(ordered, cell, side="right")
    return summed[hi] - summed[lo]


def update(q: jax.Array, state: jax.Array, action: jax.Array, reward: jax.Array,
           next_state: jax.Array, terminal: jax.Array, config: QLearningConfig,
           mask: jax.Array | None = None, sequential: jax.Array | bool = False
           ) -> jax.Array:
    """One Q-learning update for a batch of transitions (all arguments (B,)).

    With B = 1 this is exactly Q(s,a) += alpha [R + gamma max Q(s',a') - Q(s,a)].
    Transitions that share a (s, a) cell in the same batch are averaged, the cell
    stepping by alpha whatever the batch size, or with `sequential` by as many alpha
    steps as there were transitions (`averaged_add`). `mask` (B,) drops transitions.
    """
    state, action = jnp.atleast_1d(state), jnp.atleast_1d(action)
    delta = td_error(q, state, action, jnp.atleast_1d(reward), jnp.atleast_1d(next_state),
                     jnp.atleast_1d(terminal), config.gamma)
    weight = jnp.ones_like(delta) if mask is None else jnp.atleast_1d(mask).astype(delta.dtype)
    return averaged_add(q, state, action, delta, weight, config.alpha, sequential)


def averaged_add(q: jax.Array, state: jax.Array, action: jax.Array, delta: jax.Array,
                 weight: jax.Array, alpha: jax.Array, sequential: jax.Array | bool = False
                 ) -> jax.Array:
    """q[s, a] += step * delta for a batch, transitions that share a (s, a) cell
    averaged (weighted by `weight`). The cell's step is alpha (`sequential` False: n
    transitions in one cell count as one update), or 1 - (1 - alpha)^n (`sequential`
    True, per transition: n alpha-updates toward their mean target, as n transitions
    taken one after another would give were their targets equal), so a cell's evidence
    moves it as fast however many envs share one table. Order-free either way."""
    count = cell_counts(state * q.shape[-1] + action, weight)
    n = jnp.maximum(count, 1.0)
    step = jnp.where(sequential, 1.0 - (1.0 - alpha) ** n, alpha)
    return q.at[state, action].add(step * delta * weight / n)
