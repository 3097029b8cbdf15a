"""The `nao` paper's scripted arm policies as `rollout` policies: the ad-hoc controller
(Algorithm 1, whose memory is the torso angle it read one period earlier) and arms
held still. Both command a shoulder angle: run them on an env made with
`actions="shoulder_angle"` and the ad-hoc period (`adhoc_env`)."""
from __future__ import annotations

import dataclasses
from typing import Any

import jax
import jax.numpy as jnp

from mjxbal import envs
from mjxbal.agents import adhoc
from mjxbal.envs.nao.env import ARMS_DOWN
from mjxbal.loops.rollout import Policy, constant, either


def adhoc_env(**overrides: Any) -> Any:
    """The nao env at the ad-hoc controller's period, commanded by shoulder angle."""
    return envs.make("nao", control_dt=adhoc.AdhocConfig().period, actions="shoulder_angle",
                     **overrides)


def adhoc_policy(config: adhoc.AdhocConfig | None = None) -> Policy:
    """Algorithm 1 on the observation (torso pitch, pitch rate, shoulder)."""
    config = config or adhoc.AdhocConfig()

    def act(previous: jax.Array, obs: jax.Array, key: jax.Array) -> tuple[jax.Array, jax.Array]:
        del key
        return adhoc.shoulder_target(config, obs[0], obs[1], previous), obs[0]

    return Policy(act=act, init=lambda obs: obs[0])


def arms_still() -> Policy:
    """The shoulders held at the arms-down angle."""
    return constant(jnp.float32(ARMS_DOWN))


def adhoc_or_still(use_adhoc: jax.Array, angle_range: Any = None) -> Policy:
    """Ad-hoc where the traced flag holds, else arms still: one compiled rollout serves
    both. `angle_range` (traced or not) overrides the ad-hoc scaling."""
    config = adhoc.AdhocConfig()
    if angle_range is not None:
        config = dataclasses.replace(config, angle_range=angle_range)
    return either(use_adhoc, adhoc_policy(config), arms_still())
