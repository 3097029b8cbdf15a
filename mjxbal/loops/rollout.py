"""One rollout for every evaluation: `rollout(env, policy, key, task, num_steps)` runs
an episode of any policy (learned or scripted) and returns one `Trace` type.

A policy is `act(memory, obs, key) -> (action, memory)` from `init(obs)`: a greedy
Q-table, a DQN's net, the ad-hoc arm controller (whose memory is the last torso angle)
or a constant. Once the episode has ended the env state is frozen, so a trace's final
state is the state the episode ended in.

`recording(fn)` makes every rollout traced inside it also keep `fn(state)` per control
step (`Trace.frames`): a clip replays what the sweep's own compiled code computed,
without each robot's evaluation having to pass a recorder down. With `past_end` the
recorded physics runs on after the episode's end (the policy still acting), so a clip
shows what the failure test saw coming; the trace's outcome is the frozen episode's,
as without it. `rollout(..., keep_frames=True)` records `physics_frame`, what
`mjxbal.render.trajectory` draws."""
from __future__ import annotations

import contextlib
import math
from typing import Any, Callable, Iterator, NamedTuple

import jax
import jax.numpy as jnp
from flax import struct

from mjxbal.batching import tied, tree_where
from mjxbal.envs.contract import Env


def _no_memory(obs: jax.Array) -> tuple:
    del obs
    return ()


class Policy(NamedTuple):
    """`act(memory, obs, key) -> (action, memory)`, starting from `memory = init(obs)`
    (any pytree; `()` for a policy without memory)."""

    act: Callable[[Any, jax.Array, jax.Array], tuple[jax.Array, Any]]
    init: Callable[[jax.Array], Any] = _no_memory


def memoryless(choose: Callable[[jax.Array], jax.Array]) -> Policy:
    """A policy that picks its action from the observation alone."""
    return Policy(act=lambda memory, obs, key: (choose(obs), memory))


def constant(action: Any) -> Policy:
    """The same action throughout (e.g. action 0, the env's "do nothing")."""
    return memoryless(lambda obs: jnp.asarray(action))


def either(flag: jax.Array, when_true: Policy, when_false: Policy) -> Policy:
    """`when_true` where the traced `flag` holds, else `when_false`: both are computed,
    so a baseline and a learned policy vmapped over `flag` share one compiled program."""
    def act(memory, obs, key):
        a, m_a = when_true.act(memory[0], obs, key)
        b, m_b = when_false.act(memory[1], obs, key)
        return jnp.where(flag, a, b), (m_a, m_b)

    return Policy(act=act, init=lambda obs: (when_true.init(obs), when_false.init(obs)))


_RECORDERS: list[tuple[Callable[[Any], Any], bool, float]] = []


def physics_frame(state: Any) -> dict[str, jax.Array]:
    """What a drawing of an env state needs: time, qpos, mocap poses and the force
    applied to each body (the push)."""
    d = state.data
    return {"time": d.time, "qpos": d.qpos, "mocap_pos": d.mocap_pos,
            "mocap_quat": d.mocap_quat, "force": d.xfrc_applied[:, :3]}


@contextlib.contextmanager
def recording(record: Callable[[Any], Any], past_end: bool = False,
              extra_s: float = 0.0) -> Iterator[None]:
    """While tracing inside this context, rollouts keep `record(state)` of the state
    before each control step in `Trace.frames` (leading axis: the step); with
    `past_end`, of a copy of the episode that runs on after it has ended, for `extra_s`
    seconds past the rollout's own length too (the outcome stays the rollout's)."""
    _RECORDERS.append((record, past_end, extra_s if past_end else 0.0))
    try:
        yield
    finally:
        _RECORDERS.pop()


@struct.dataclass
class Trace:
    """How an episode went. Per step (only with `keep_steps`, else None): `obs[t]` the
    observation before action t, `actions[t]` that action, `alive[t]` 1.0 while the
    episode was still running when it was taken. Per episode: `end_step` (control steps
    until it ended, or num_steps), `failed`, `nonfinite`, the return, and the env's
    declared `metrics` as they stood at the end."""

    end_step: jax.Array
    failed: jax.Array
    nonfinite: jax.Array
    episode_return: jax.Array
    metrics: dict[str, jax.Array]
    obs: jax.Array | None = None
    actions: jax.Array | None = None
    alive: jax.Array | None = None
    frames: Any = None

    @property
    def survived(self) -> jax.Array:
        return 1.0 - self.failed


def rollout(env: Env, policy: Policy, key: jax.Array, task: Any = None,
            num_steps: int | None = None, keep_steps: bool = False,
            keep_frames: bool = False) -> Trace:
    """`num_steps` control steps (default `env.max_steps`) of `policy` from
    `env.reset(key, task)` (task None: the env's default), without restarting after the
    episode ends. The policy's keys are drawn from `key` too. `keep_frames` records
    `physics_frame` per step, as `recording(physics_frame, past_end=True)` does."""
    num_steps = env.max_steps if num_steps is None else num_steps
    record, past_end, extra_s = ((physics_frame, True, 0.0) if keep_frames
                                 else _RECORDERS[-1] if _RECORDERS else (None, False, 0.0))
    recorded_steps = num_steps + (int(math.ceil(extra_s / env.dt - 1e-9)) if extra_s > 0 else 0)
    start = env.reset(key, task)
    k_policy = jax.random.fold_in(key, 1)

    def body(carry, t):
        s, running, memory, ret = carry
        seen_state = running if past_end else s
        # While the episode runs `running` is `s`; after, the policy drives the copy.
        action, new_memory = policy.act(memory, seen_state.obs, jax.random.fold_in(k_policy, t))
        live = (s.done <= 0) & (t < num_steps)
        stepped = env.step(seen_state, action, task)
        nxt = tree_where(live, stepped, s)
        ret = ret + jnp.where(live, nxt.reward, 0.0)
        seen = (s.obs, action, live.astype(jnp.float32)) if keep_steps else None
        frame = record(seen_state) if record else None
        return (nxt, stepped if past_end else (), new_memory, ret), (seen, frame)

    memory = policy.init(start.obs)
    first_action, _ = policy.act(memory, start.obs, k_policy)
    carry = tied((start, start if past_end else (), memory, jnp.zeros((), jnp.float32)),
                 (start, task, key, first_action))
    (final, _, _, ret), (seen, frames) = jax.lax.scan(body, carry,
                                                      jnp.arange(recorded_steps,
                                                                 dtype=jnp.int32))
    ended = final.done > 0
    obs, actions, alive = (jax.tree.map(lambda x: x[:num_steps], seen) if keep_steps
                           else (None, None, None))
    return Trace(end_step=jnp.where(ended, final.step, num_steps).astype(jnp.int32),
                 failed=final.failed, nonfinite=final.nonfinite, episode_return=ret,
                 metrics=final.metrics, obs=obs, actions=actions, alive=alive, frames=frames)
