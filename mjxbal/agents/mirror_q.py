"""A Q-table that cannot tell left from right, with a safe fallback to the baseline.

For a problem with a mirror symmetry (a laterally symmetric robot: some features change
sign in the mirror, and each action has a mirror action), a state and its mirror image
share one row of the table: every state index is mapped to a canonical one (the smaller
of itself and its mirror), and the action is mirrored with it. A state that is its own
mirror (every mirrored feature in the middle cell) keeps its row symmetric after every
update (Q(s, a) = Q(s, mirror a), averaged), and its greedy action is chosen among the
actions that are their own mirror, so the greedy policy of any table is exactly
mirror-symmetric, ties included.

Safe policy improvement with baseline bootstrapping (SPIBB; Laroche, Trichelair and
Tachet des Combes, ICML 2019), for a deterministic baseline (action 0): the visits of
each (canonical state, action) are counted; the deployed policy may pick only actions
tried at least `min_visits` times there, and keeps the baseline's action wherever the
baseline's own action has fewer visits than that. With `min_visits` 0 it is the plain
greedy policy.

It knows nothing of robots: states come from a `Discretiser` whose mirrored features
have ranges symmetric about zero.
"""
from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
from flax import struct

from mjxbal.agents.discretise import Discretiser
from mjxbal.agents.qlearning import QLearningConfig, averaged_add


@struct.dataclass
class Mirror:
    """The symmetry: `flip[i]` when feature i changes sign in the mirror, and
    `actions[a]` the mirror of action a (an involution)."""

    flip: jax.Array
    actions: jax.Array

    @classmethod
    def make(cls, disc: Discretiser, flip: tuple[bool, ...], actions: tuple[int, ...]
             ) -> "Mirror":
        low, high = np.asarray(disc.low), np.asarray(disc.high)
        flip_np = np.asarray(flip, bool)
        if flip_np.shape != low.shape:
            raise ValueError("flip needs one entry per discretised feature")
        if not np.allclose(low[flip_np], -high[flip_np]):
            raise ValueError("a mirrored feature's range must be symmetric about zero")
        perm = np.asarray(actions, np.int32)
        if (sorted(perm.tolist()) != list(range(perm.size))
                or (perm[perm] != np.arange(perm.size)).any()):
            raise ValueError("the action mirror must be a permutation that is its own inverse")
        return cls(flip=jnp.asarray(flip_np), actions=jnp.asarray(perm))


def mirror_state(disc: Discretiser, mirror: Mirror, state: jax.Array) -> jax.Array:
    """The index of the mirror image of state index `state` (cell b of a flipped
    feature becomes bins - 1 - b)."""
    n = int(disc.low.shape[0])
    radix = disc.bins ** jnp.arange(n, dtype=jnp.int32)
    cells = (state[..., None] // radix) % disc.bins
    cells = jnp.where(mirror.flip, disc.bins - 1 - cells, cells)
    return (cells * radix).sum(-1)


def canonical(disc: Discretiser, mirror: Mirror, obs: jax.Array
              ) -> tuple[jax.Array, jax.Array, jax.Array]:
    """(row, flipped, own_mirror) of an observation: the row it shares with its mirror
    image, whether its actions are mirrored to reach that row, and whether the state
    is its own mirror."""
    s = disc(obs)
    m = mirror_state(disc, mirror, s)
    return jnp.minimum(s, m), m < s, m == s


def _choosable(mirror: Mirror, own_mirror: jax.Array) -> jax.Array:
    """(..., actions) mask: in a state that is its own mirror, only actions that are
    their own mirror (a symmetric state must get a symmetric answer)."""
    self_action = mirror.actions == jnp.arange(mirror.actions.shape[0])
    return self_action | ~own_mirror[..., None]


def choose(values: jax.Array, visits: jax.Array, flipped: jax.Array, own: jax.Array,
           mirror: Mirror, min_visits: float = 0.0) -> jax.Array:
    """The greedy action, in the observation's frame, from its canonical row's values
    and visits (..., actions), under SPIBB with `min_visits` (0: plain greedy); ties go
    to the lowest action index of the row."""
    allowed = _choosable(mirror, own) & (visits >= min_visits)
    a = jnp.argmax(jnp.where(allowed, values, -jnp.inf), axis=-1).astype(jnp.int32)
    a = jnp.where(visits[..., 0] >= min_visits, a, 0)   # the baseline, bootstrapped
    return jnp.where(flipped, mirror.actions[a], a).astype(jnp.int32)


def greedy(q: jax.Array, visits: jax.Array, disc: Discretiser, mirror: Mirror,
           obs: jax.Array, min_visits: float = 0.0) -> jax.Array:
    """The greedy action of table `q` for an observation (see `choose`)."""
    row, flipped, own = canonical(disc, mirror, obs)
    return choose(q[row], visits[row], flipped, own, mirror, min_visits)


def _value(q: jax.Array, disc: Discretiser, mirror: Mirror, obs: jax.Array,
           offset: jax.Array) -> jax.Array:
    """max over the choosable actions of the observation's row."""
    row, _, own = canonical(disc, mirror, obs)
    return jnp.where(_choosable(mirror, own), q[row + offset], -jnp.inf).max(-1)


def update(q: jax.Array, visits: jax.Array, disc: Discretiser, mirror: Mirror,
           obs: jax.Array, action: jax.Array, reward: jax.Array, next_obs: jax.Array,
           terminal: jax.Array, config: QLearningConfig, mask: jax.Array | None = None,
           offset: jax.Array | int = 0, sequential: jax.Array | bool = False
           ) -> tuple[jax.Array, jax.Array]:
    """One Q-learning update of a batch of transitions (obs (B, n), the rest (B,)) in
    the canonical rows, transitions sharing a cell averaged (as `qlearning.update`);
    then every updated row that is its own mirror made symmetric. Returns the table
    and the visit counts. `offset` (B,) shifts each transition's rows: several
    learners' tables stacked in one (learner k's rows start at k * num_states);
    `sequential` (B,) picks each transition's step rule (`qlearning.averaged_add`)."""
    row, flipped, own = canonical(disc, mirror, obs)
    row = row + offset
    a = jnp.where(flipped, mirror.actions[action], action)
    value = _value(q, disc, mirror, next_obs, offset)
    target = reward + config.gamma * (1.0 - terminal) * value
    delta = target - q[row, a]
    weight = jnp.ones_like(delta) if mask is None else mask.astype(delta.dtype)
    q = averaged_add(q, row, a, delta, weight, config.alpha, sequential)
    # a state that is its own mirror: the visit counts the mirror action too, and the
    # row is averaged with its mirror (x + y == y + x in floats: exactly symmetric)
    a_m = mirror.actions[a]
    visits = visits.at[row, a].add(weight)
    visits = visits.at[row, a_m].add(jnp.where(own & (a_m != a), weight, 0.0))
    both = 0.5 * (q[row] + q[row][:, mirror.actions])
    q = q.at[row].set(jnp.where(own[:, None], both, q[row]))
    return q, visits
