"""Rollouts of scripted arm policies on `nao`: the paper's ad-hoc controller and arms
held still, as pure functions (vmap them over start keys)."""
from __future__ import annotations

from typing import Any

import jax
import jax.numpy as jnp
from flax import struct

from mjxbal.agents import adhoc
from mjxbal.envs.nao import ARMS_DOWN


@struct.dataclass
class Trace:
    """`obs[t]` = (torso pitch, pitch rate, shoulder) after control step t (NaN once the
    robot has fallen); `end_step` = control steps until the fall, or the rollout length;
    `nonfinite` = 1.0 when the physics blew up (that counts as a fall too)."""

    obs: jax.Array
    end_step: jax.Array
    failed: jax.Array
    nonfinite: jax.Array


def rollout(env: Any, key: jax.Array, params: Any, num_steps: int, policy: str,
            config: adhoc.AdhocConfig | None = None, adhoc_flag: Any = None) -> Trace:
    """`num_steps` control steps from `env.reset(key, params)` under `policy`:
    "adhoc" (Algorithm 1), "still" (arms held at pi/2), or "either": ad-hoc where the
    traced `adhoc_flag` is true, still elsewhere (both in one compiled program)."""
    if policy not in ("adhoc", "still", "either"):
        raise ValueError(f"unknown scripted policy {policy!r}")
    config = config or adhoc.AdhocConfig()
    use_adhoc = jnp.asarray(policy == "adhoc" if policy != "either" else adhoc_flag)

    def body(carry, _):
        s, previous = carry
        target = jnp.where(use_adhoc, adhoc.shoulder_target(config, s.obs[0], s.obs[1], previous),
                           jnp.float32(ARMS_DOWN))
        nxt = env.step_target(s, target, params)
        nxt = jax.tree.map(lambda a, b: jnp.where(s.done > 0, a, b), s, nxt)
        seen = jnp.where(nxt.failed > 0, jnp.nan, nxt.obs)
        return (nxt, s.obs[0]), seen

    start = env.reset(key, params)
    (final, _), obs = jax.lax.scan(body, (start, start.obs[0]), None, length=num_steps)
    end = jnp.where(final.failed > 0, final.step, num_steps)
    return Trace(obs=obs, end_step=end.astype(jnp.int32), failed=final.failed,
                 nonfinite=final.info["nonfinite"])
