"""Map continuous observations to the index of a cell in a regular grid, so that a
tabular learner can serve any env whose observations are a flat float vector."""
from __future__ import annotations

from typing import Sequence

import jax
import jax.numpy as jnp
from flax import struct


@struct.dataclass
class Discretiser:
    """A regular grid over [low, high] with `bins` cells per feature; values outside
    the range fall into the end cells. The state index is mixed-radix over features."""

    low: jax.Array
    high: jax.Array
    bins: int = struct.field(pytree_node=False)

    @classmethod
    def make(cls, low: Sequence[float], high: Sequence[float], bins: int) -> "Discretiser":
        low, high = jnp.asarray(low, jnp.float32), jnp.asarray(high, jnp.float32)
        if low.shape != high.shape or low.ndim != 1:
            raise ValueError("low and high must be 1-D and of the same length")
        if bins < 1 or not bool((high > low).all()):
            raise ValueError("need bins >= 1 and high > low for every feature")
        return cls(low=low, high=high, bins=int(bins))

    @property
    def num_states(self) -> int:
        return self.bins ** int(self.low.shape[0])

    def cell(self, obs: jax.Array) -> jax.Array:
        """Per-feature cell (..., n_features) of an observation (..., n_features)."""
        frac = (obs - self.low) / (self.high - self.low)
        return jnp.clip(jnp.floor(frac * self.bins), 0, self.bins - 1).astype(jnp.int32)

    def __call__(self, obs: jax.Array) -> jax.Array:
        """State index (...,) in [0, num_states)."""
        cells = self.cell(obs)
        radix = self.bins ** jnp.arange(cells.shape[-1], dtype=jnp.int32)
        return (cells * radix).sum(-1)
