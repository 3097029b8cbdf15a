"""Map continuous observations to the index of a cell in a regular grid, so that a
tabular learner can serve any env whose observations are a flat float vector."""
from __future__ import annotations

from typing import Sequence

import jax
import jax.numpy as jnp
import numpy as np
from flax import struct


@struct.dataclass
class Discretiser:
    """A regular grid over [low, high] with `bins` cells per feature; values outside
    the range fall into the end cells. The state index is mixed-radix over features.
    `features` picks the observation's entries it reads (None: all of them), for an env
    whose observation carries more than the learner's state."""

    low: jax.Array
    high: jax.Array
    bins: int = struct.field(pytree_node=False)
    features: tuple[int, ...] | None = struct.field(pytree_node=False, default=None)

    @classmethod
    def make(cls, low: Sequence[float], high: Sequence[float], bins: int,
             features: Sequence[int] | None = None) -> "Discretiser":
        # checked in numpy, so that a grid can be made inside a traced function too
        low, high = np.asarray(low, np.float32), np.asarray(high, np.float32)
        if low.shape != high.shape or low.ndim != 1:
            raise ValueError("low and high must be 1-D and of the same length")
        if bins < 1 or not bool((high > low).all()):
            raise ValueError("need bins >= 1 and high > low for every feature")
        if features is not None and len(features) != low.shape[0]:
            raise ValueError("features must name one observation entry per feature")
        return cls(low=jnp.asarray(low), high=jnp.asarray(high), bins=int(bins),
                   features=None if features is None else tuple(int(i) for i in features))

    @property
    def num_states(self) -> int:
        return self.bins ** int(self.low.shape[0])

    def cell(self, obs: jax.Array) -> jax.Array:
        """Per-feature cell (..., n_features) of an observation (..., n_obs)."""
        if self.features is not None:
            obs = obs[..., jnp.asarray(self.features)]
        frac = (obs - self.low) / (self.high - self.low)
        return jnp.clip(jnp.floor(frac * self.bins), 0, self.bins - 1).astype(jnp.int32)

    def __call__(self, obs: jax.Array) -> jax.Array:
        """State index (...,) in [0, num_states)."""
        cells = self.cell(obs)
        radix = self.bins ** jnp.arange(cells.shape[-1], dtype=jnp.int32)
        return (cells * radix).sum(-1)
