"""Monte Carlo control with a Q-table, as pure JAX functions (the arm paper's hammering
learner, section V-A): epsilon-greedy episodes, then after each episode
Q(s, a) <- Q(s, a) + alpha (G - Q(s, a)) along the visited (s, a), G the discounted
return from that visit; alpha is large when the episode's reward beat the previous
episode's and small otherwise; epsilon = scale / (k n + 1) in the episode number n.

It knows nothing of robots: states are integer cells (see `Discretiser`), actions
integers, rewards floats. A visit is one run of identical (state, action) (the paper
adds up energy "each time the state changes"); cells visited in several runs of one
episode are updated once, with the mean of their returns, so that the step size per
cell stays alpha however often the episode came back to it.
"""
from __future__ import annotations

import jax
import jax.numpy as jnp
from flax import struct

from mjxbal.agents.qlearning import cell_counts


@struct.dataclass
class MCConfig:
    """The paper's hyperparameters; pytree fields, so a grid of them can be vmapped."""

    gamma: float = 0.99
    alpha_better: float = 0.8     # when this episode's reward beat the previous one's
    alpha_worse: float = 0.05
    epsilon_scale: float = 0.5
    epsilon_k: float = 0.25
    # readings of the paper's action selection (1.0 = yes): decide again only when the
    # discretised state changes (else every control step, the action held in between);
    # compare epsilon with one random value per episode (else one per decision)
    decide_on_change: float = 0.0
    epsilon_per_episode: float = 0.0


def epsilon(config: MCConfig, episode: jax.Array) -> jax.Array:
    """The exploration rate of episode `episode` (0-based): scale / (k n + 1)."""
    return config.epsilon_scale / (config.epsilon_k * episode.astype(jnp.float32) + 1.0)


def explores(config: MCConfig, episode: jax.Array, key: jax.Array) -> jax.Array:
    """Whether a random value falls below epsilon(episode): the epsilon-greedy coin."""
    return jax.random.uniform(key) < epsilon(config, episode)


def step_size(config: MCConfig, reward: jax.Array, previous_reward: jax.Array) -> jax.Array:
    """alpha: `alpha_better` when the episode's reward beats the previous episode's."""
    return jnp.where(reward > previous_reward, config.alpha_better, config.alpha_worse)


def visit_returns(config: MCConfig, visit_step: jax.Array, final_step: jax.Array,
                  final_reward: jax.Array) -> jax.Array:
    """G of each visit when the only reward, `final_reward`, comes after the episode's
    last action (taken at step `final_step`): gamma ** (final_step - visit_step) R."""
    return config.gamma ** (final_step - visit_step).astype(jnp.float32) * final_reward


def update(q: jax.Array, cells: jax.Array, actions: jax.Array, returns: jax.Array,
           valid: jax.Array, alpha: jax.Array) -> jax.Array:
    """Q(s, a) += alpha (mean G - Q(s, a)) over the valid visits (all arguments (L,)):
    one step per distinct (s, a), its visits' returns averaged."""
    rows = jnp.zeros(1, jnp.int32)
    return update_rows(q[None], rows, cells[None], actions[None], returns[None], valid[None],
                       jnp.asarray(alpha)[None])[0]


def update_rows(tables: jax.Array, rows: jax.Array, cells: jax.Array, actions: jax.Array,
                returns: jax.Array, valid: jax.Array, alpha: jax.Array) -> jax.Array:
    """`update` of the tables `rows` (K,) of a stack of tables (B, S, A), each with its
    visits (K, L) and step size (K,): a scatter into the stack, so that updating a few
    runs of a large batch touches only their visited cells."""
    flat = cells * tables.shape[-1] + actions
    weight = valid.astype(jnp.float32)
    count = jax.vmap(cell_counts)(flat, weight)
    at = (rows[:, None], cells, actions)
    delta = (returns - tables[at]) * weight / jnp.maximum(count, 1.0)
    return tables.at[at].add(alpha[:, None] * delta)
