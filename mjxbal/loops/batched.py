"""`jax.jit(jax.vmap(env.reset))` and `jax.jit(jax.vmap(env.step))` that a second run
of the same script loads instead of tracing.

The persistent compile cache (`mjxbal.make` turns it on) skips XLA's compile on a second
run, but tracing an MJX step (seconds: a few thousand primitives, batched once more for
the substeps' scan) and lowering it are paid again in every process. `jit_vmap(env.step)`
exports the batched program on its first call (`mjxbal.exported`, beside the XLA cache)
under a key made of the env (its class, config, timing and every array and number it
holds, its model's included), the arguments' shapes and structure, mjxbal's source and
the package versions; the next run with the same key loads it. Where the cache is off
(MJXBAL_COMPILE_CACHE=0, or MJXBAL_EXPORTED=0) it is plain `jax.jit(jax.vmap(...))`."""
from __future__ import annotations

import hashlib
from typing import Any, Callable

import jax
import numpy as np

from mjxbal import exported, stack
from mjxbal.envs.contract import Env

METHODS = ("reset", "step")


def env_fingerprint(env: Env) -> str:
    """A hash of what an env's programs are a function of: its class, its config, and
    every number, string and array among its attributes (the MJX model's included); an
    object that is neither (the native `MjModel`, a function) counts by its type."""
    digest = hashlib.sha256(f"{type(env).__module__}.{type(env).__qualname__}".encode())
    for name in sorted(vars(env)):
        digest.update(name.encode())
        for leaf in jax.tree.leaves(vars(env)[name]):
            if hasattr(leaf, "shape") and hasattr(leaf, "dtype"):
                array = np.asarray(leaf)
                digest.update(f"{array.shape}{array.dtype}".encode() + array.tobytes())
            elif isinstance(leaf, (bool, int, float, str, type(None))):
                digest.update(repr(leaf).encode())
            else:
                digest.update(type(leaf).__qualname__.encode())
    return digest.hexdigest()[:32]


def jit_vmap(method: Callable[..., Any], cache_dir: str | None = None) -> Callable[..., Any]:
    """`jax.jit(jax.vmap(method))` for an env's bound `reset` or `step`, every argument
    batched along its first axis (keys; states and actions; tasks, if given, one per
    world), exported on its first call and loaded by the next run's. The programs are
    kept beside the XLA cache `cache_dir` (default: the one jax is configured with)."""
    env = getattr(method, "__self__", None)
    name = getattr(method, "__name__", None)
    if not isinstance(env, Env) or name not in METHODS:
        raise TypeError(f"jit_vmap takes an env's bound reset or step (env.step), not {method!r}")
    batched = jax.vmap(method)
    store = exported.for_job({"env": env_fingerprint(env), "method": name,
                              "versions": stack.COUPLED}, cache_dir, models=False)
    if store is None:
        return jax.jit(batched)
    programs: dict[Any, Callable[..., Any]] = {}

    def call(*args: Any) -> Any:
        leaves, tree = jax.tree.flatten(args)
        signature = (tree, tuple((np.shape(x), str(getattr(x, "dtype", type(x).__name__))) for x in leaves))
        if signature not in programs:
            if not exported.storable(args):
                programs[signature] = jax.jit(batched)
            else:
                programs[signature] = store.compile(batched, args, f"{env.name}.{name}")[0]
        return programs[signature](*args)

    return call
