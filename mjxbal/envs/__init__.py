"""Robot environments, one package per robot (`envs/<name>/`), beside what they share:
`contract` (the `Env` base every env subclasses, its `State`, action specs and step
template), `base` (model loading, physics substeps, centre-of-mass kinematics, floor
gaps), `push` (the push task) and `capture` (the capture-point bound).

`make(name, **config)` (also `mjxbal.make`) builds any env of the one registry
(`mjxbal.registry`). Importing this package does not import JAX or MuJoCo (`PushTask`,
`State` and `Env` load on first use), so that the command lines can check their
arguments in a fraction of a second before paying for those imports. It does check the
installed versions of the coupled stack (`mjxbal.stack`): a mismatch raises ImportError
naming it; and, unless JAX has started already, it compiles XLA:CPU without fused
multiply-adds (`devices.exact_arithmetic`: a row's result is then the same bits at any
batch width, chunk or device count; MJXBAL_EXACT=0 leaves XLA as it is)."""
from __future__ import annotations

from typing import Any

from mjxbal import devices, registry, stack

stack.require()   # a mismatched jax / mujoco / mujoco-mjx fails here, in one clear line
devices.exact_arithmetic()   # rows the same bits at any batch width (see `devices`)


def make(name: str, **config: Any) -> Any:
    """Build env `name` (see `mjxbal.registry.env_names()`); keyword arguments override
    its config's fields, e.g. `make("ars", episode_time=3.0)`. Turns on the persistent
    compile cache for library use (`compile_cache.enable_for_library`: a second run of
    a script skips XLA's compiles; MJXBAL_COMPILE_CACHE=0 leaves it off)."""
    from mjxbal import compile_cache

    compile_cache.enable_for_library()
    return registry.make(name, **config)


def __getattr__(name: str) -> Any:
    if name == "PushTask":
        from mjxbal.envs.push import PushTask
        return PushTask
    if name in ("State", "Env", "Discrete", "Box"):
        from mjxbal.envs import contract
        return getattr(contract, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

