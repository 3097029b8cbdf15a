"""Robot environments: `make(name)` returns an env that meets `contract.Env`, with pure
`reset(key, task)` and `step(state, action, task)`.

Each env is a module here with a `make(**overrides)`, listed once in `ENVS`. Importing
this package does not import JAX or MuJoCo (`PushTask` and `State` load on first use),
so that the command lines can check their arguments in a fraction of a second before
paying for those imports. It does check the installed versions of the coupled stack
(`mjxbal.stack`): a mismatch raises ImportError naming it."""
from __future__ import annotations

import importlib
from typing import Any

from mjxbal import stack

stack.require()   # a mismatched jax / mujoco / mujoco-mjx fails here, in one clear line

ENVS: dict[str, str] = {
    "ars": "mjxbal.envs.ars",
    "nao": "mjxbal.envs.nao",
    "arm": "mjxbal.envs.arm",
    "arm_whiteboard": "mjxbal.envs.arm_whiteboard",
    "darwin": "mjxbal.envs.darwin",
    "hoap2": "mjxbal.envs.hoap2",
}
ROBOTS: tuple[str, ...] = tuple(ENVS)


def make(name: str, **config: Any) -> Any:
    """Build the env of robot `name`; keyword arguments override its config fields,
    e.g. `make("ars", episode_time=3.0)`."""
    if name not in ENVS:
        raise ValueError(f"unknown robot {name!r}; known: {', '.join(ROBOTS)}")
    return importlib.import_module(ENVS[name]).make(**config)


def __getattr__(name: str) -> Any:
    if name == "PushTask":
        from mjxbal.envs.push import PushTask
        return PushTask
    if name in ("State", "Env"):
        from mjxbal.envs import contract
        return getattr(contract, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = ["ENVS", "ROBOTS", "Env", "PushTask", "State", "make"]
