"""What the arms can do, reacting: every single arm swing held from a given control
step to the episode's end, on each direction's baseline threshold and the impulses
above it. From the episode's start (0.2 s before the push: anticipation, which the
sweep's `--authority on` measures) and from the push's first control step on (what a
controller that senses the push can at best do with one swing): the ceiling a reactive
tabular learner with these actions meets, unless a sequence of swings beats every
single one."""
from __future__ import annotations

from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from mjxbal.envs.contract import Env
from mjxbal.envs.push import PushTask
from mjxbal.loops.rollout import Policy, rollout
from mjxbal.runner.pieces import Runner


def swing_from(action: jax.Array, start: jax.Array) -> Policy:
    """Arms held until control step `start`, then `action` to the end."""
    return Policy(act=lambda step, obs, key: (jnp.where(step >= start, action, 0), step + 1),
                  init=lambda obs: jnp.int32(0))


def extra_survived(ok: np.ndarray) -> np.ndarray:
    """(..., offsets, actions) outcomes -> (...,) the most offsets above the threshold
    survived in a row, each by its best swing."""
    above = np.asarray(ok).any(-1)[..., 1:]
    return np.where(above.all(-1), above.shape[-1], np.argmin(above, axis=-1))


def measure(env: Env, dirs_deg: np.ndarray, base: np.ndarray, above: int,
            starts: np.ndarray, runner: Runner) -> dict[str, Any]:
    """Per start step and direction, the impulse the best single swing adds."""
    actions = np.arange(1, env.num_actions)
    d, o, s, a = np.meshgrid(np.arange(dirs_deg.size), np.arange(above + 1),
                             np.arange(starts.size), actions, indexing="ij")
    tasks = jax.vmap(PushTask.make)(jnp.asarray(np.deg2rad(dirs_deg)[d].ravel()),
                                    jnp.asarray((base[d] + o).ravel()))
    rows = (tasks, jnp.asarray(a.ravel(), jnp.int32), jnp.asarray(starts[s].ravel(), jnp.int32))

    def block(_, task, action, start):
        return jax.vmap(lambda t, x, k: rollout(env, swing_from(x, k), jax.random.PRNGKey(0),
                                                t, env.max_steps).survived)(task, action, start)

    ok = runner.blocks("authority", "authority block", block, None, rows, 512, env.max_steps)
    ok = np.asarray(ok).reshape(d.shape) > 0.5            # (dirs, offsets, starts, actions)
    extra = extra_survived(np.moveaxis(ok, 2, 0))           # (starts, dirs)
    return {"directions_deg": dirs_deg.tolist(), "baseline": base.tolist(),
            "start_steps": starts.tolist(), "extra": extra.tolist(),
            "ratio": ((base[None] + extra) / base[None]).round(4).tolist()}
