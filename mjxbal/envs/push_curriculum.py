"""Where a push-recovery learner's training pushes are drawn: uniformly, or around the
impulse the learner itself is currently failing at, direction by direction.

A learner gets evidence about a push only where its choice can change the outcome: a
push far below its threshold is survived whatever it does, one far above is lost. The
staircase (the up-down method of psychophysics) keeps, per learner and direction
sector, a level that rises by `step` N·s after survived training episodes and falls by
as much after falls (by their mean outcome, where several end at once), so it settles
where the learner's own (exploring) policy survives half of its pushes; pushes are
drawn uniformly within `width` of it. It is told nothing of any evaluation: only the
outcomes of its own training episodes.

Sectors are taken on the direction folded onto [0, pi] (theta and -theta share one),
for a robot with a left-right symmetry whose learner shares a state and its mirror
image. Several learners are held at once ((learners, sectors) levels), each with a
traced flag choosing the staircase or the uniform draw, so both run in one program."""
from __future__ import annotations

import jax
import jax.numpy as jnp
from flax import struct

from mjxbal.envs.push import PushTask


@struct.dataclass
class PushSampler:
    """Each learner's levels (learners, sectors) in N·s and whether it draws from them
    (`staircase` (learners,) bool; else uniform on [0, max_impulse])."""

    level: jax.Array
    staircase: jax.Array
    max_impulse: float = struct.field(pytree_node=False)
    width: float = struct.field(pytree_node=False, default=4.0)
    step: float = struct.field(pytree_node=False, default=0.5)

    @classmethod
    def make(cls, staircase: jax.Array, max_impulse: float, sectors: int = 12,
             start: float | None = None, width: float = 4.0, step: float = 0.5
             ) -> "PushSampler":
        """Levels all at `start` (default: 40 % of `max_impulse`)."""
        staircase = jnp.asarray(staircase, bool)
        first = 0.4 * max_impulse if start is None else start
        level = jnp.full((staircase.shape[0], sectors), first, jnp.float32)
        return cls(level=level, staircase=staircase, max_impulse=float(max_impulse),
                   width=float(width), step=float(step))

    def sector(self, direction: jax.Array) -> jax.Array:
        """The folded sector of a direction (rad)."""
        folded = jnp.abs(jnp.mod(direction + jnp.pi, 2 * jnp.pi) - jnp.pi)   # in [0, pi]
        n = self.level.shape[-1]
        return jnp.clip(jnp.floor(folded / jnp.pi * n), 0, n - 1).astype(jnp.int32)

    def draw(self, key: jax.Array, learner: jax.Array) -> PushTask:
        """One training push for `learner`: direction uniform on the circle, impulse
        around its level there (staircase) or uniform on [0, max_impulse]."""
        k_dir, k_imp = jax.random.split(key)
        direction = jax.random.uniform(k_dir, maxval=2 * jnp.pi)
        u = jax.random.uniform(k_imp)
        around = self.level[learner, self.sector(direction)] + self.width * (2 * u - 1)
        impulse = jnp.where(self.staircase[learner], around, self.max_impulse * u)
        return PushTask.make(direction, jnp.clip(impulse, 0.0, self.max_impulse))

    def observe(self, task: PushTask, learner: jax.Array, ended: jax.Array,
                failed: jax.Array) -> "PushSampler":
        """The levels after a batch of env steps (all (envs,)): in every learner's
        sector where episodes ended, the level moves by `step` times their mean outcome
        (+1 survived, -1 fell), so a batch of envs ending together moves it one step,
        not one per env."""
        cell = learner * self.level.shape[-1] + self.sector(task.direction)
        endf = ended.astype(jnp.float32)
        outcome = jnp.where(failed, -1.0, 1.0) * endf
        size = self.level.size
        total = jnp.zeros(size).at[cell].add(outcome)
        count = jnp.zeros(size).at[cell].add(endf)
        move = self.step * total / jnp.maximum(count, 1.0)
        level = self.level + move.reshape(self.level.shape)
        return self.replace(level=jnp.clip(level, 0.0, self.max_impulse))
