"""The paper's fixed-length executions on the stand: a controller runs a set number of
actions (ad-hoc 300, DQN 200) whatever happens, the poles catching the robot when it
tips, as in Figures 5 and 7; and what is read off each trace.

What each trace is scored by, fixed before measuring:
- `first_contact_s`: time of the head's first pole contact (inf: never);
- `recoveries`: pole contacts after which the torso came back within `UPRIGHT` rad of
  upright (the paper's upright band) before the next contact or the end;
- `grows`: an oscillation that grows over at least `GROW_S` s before the first contact
  (Fig. 5): the first contact (if any) at or after `GROW_S`, at least two sign changes
  of the pitch before it, and of the half-swings after the first sign change (the one
  before it is the start's nudge), the last peak above `GROWTH` x the first.
"""
from __future__ import annotations

from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
from flax import struct

from mjxbal.envs.contract import Env
from mjxbal.loops.rollout import Policy

UPRIGHT = 0.05  # rad
GROW_S = 5.0    # s
GROWTH = 1.5


@struct.dataclass
class Execution:
    """Per control step: torso pitch (rad), shoulder pitch (rad), head on a pole."""

    pitch: jax.Array
    shoulder: jax.Array
    pole: jax.Array


def execution_env_config(**overrides: Any) -> dict[str, Any]:
    """Config overrides that turn a training env into an execution on the stand: no
    fall angle and no pole ends the run, only the action count does."""
    return {"poles_end": False, "fall_angle": 10.0, "max_steps": 100_000} | overrides


def execute(env: Env, policy: Policy, key: jax.Array, num_steps: int) -> Execution:
    """`num_steps` actions of `policy` from `env.reset(key)` (an env made with
    `execution_env_config`)."""
    start = env.reset(key)

    def body(carry, t):
        s, memory = carry
        action, memory = policy.act(memory, s.obs, jax.random.fold_in(key, t))
        s = env.step(s, action)
        return (s, memory), (s.obs[0], s.obs[2], env.touched_pole(s))

    _, (pitch, shoulder, pole) = jax.lax.scan(body, (start, policy.init(start.obs)),
                                              jnp.arange(num_steps, dtype=jnp.int32))
    return Execution(pitch=pitch, shoulder=shoulder, pole=pole)


def first_contact_s(pole: np.ndarray, dt: float) -> float:
    """Seconds to the first pole contact of one trace (inf: none)."""
    hit = np.flatnonzero(pole)
    return float((hit[0] + 1) * dt) if hit.size else float("inf")


def recoveries(pitch: np.ndarray, pole: np.ndarray) -> int:
    """Pole contacts of one trace followed by a return within `UPRIGHT` of upright."""
    pole = np.asarray(pole, bool)
    starts = np.flatnonzero(pole & ~np.concatenate([[False], pole[:-1]]))
    count = 0
    for i, s in enumerate(starts):
        end = starts[i + 1] if i + 1 < len(starts) else len(pole)
        after = np.arange(s, end)
        after = after[~pole[after]]
        count += bool(after.size and (np.abs(pitch[after]) < UPRIGHT).any())
    return count


def grows(pitch: np.ndarray, pole: np.ndarray, dt: float) -> bool:
    """Whether one trace shows an oscillation growing over `GROW_S` s before the first
    pole contact (see the module docstring)."""
    first = first_contact_s(pole, dt)
    if first < GROW_S:
        return False
    before = np.asarray(pitch)[:len(pitch) if np.isinf(first) else int(round(first / dt)) - 1]
    sign = np.sign(before)
    flips = np.flatnonzero(sign[1:] * sign[:-1] < 0) + 1
    if flips.size < 2:
        return False
    peaks = [h.max() for h in np.split(np.abs(before), flips)[1:]]
    return bool(peaks[-1] > GROWTH * peaks[0])


def scores(ex: Execution, dt: float) -> dict[str, np.ndarray]:
    """Each trace's first contact, recoveries and growth (leading axes kept)."""
    pitch, pole = np.asarray(ex.pitch), np.asarray(ex.pole)
    flat_p, flat_c = pitch.reshape(-1, pitch.shape[-1]), pole.reshape(-1, pole.shape[-1])
    shape = pitch.shape[:-1]
    first = np.array([first_contact_s(c, dt) for c in flat_c]).reshape(shape)
    rec = np.array([recoveries(p, c) for p, c in zip(flat_p, flat_c, strict=True)]).reshape(shape)
    grow = np.array([grows(p, c, dt) for p, c in zip(flat_p, flat_c, strict=True)]).reshape(shape)
    return {"first_contact_s": first, "recoveries": rec, "grows": grow}
