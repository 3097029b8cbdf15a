"""Robot environments: `make(name)` returns an env with pure `reset(key, params)` and
`step(state, action, params)` methods (see `base.State`).

Importing this package does not import JAX or MuJoCo (`PushParams` and `State` load on
first use), so that the command lines can check their arguments in a fraction of a
second before paying for those imports."""
from __future__ import annotations

from typing import Any, Callable

_REGISTRY: dict[str, Callable[..., Any]] = {}


def _ars(**overrides: Any) -> Any:
    import dataclasses

    from mjxbal.envs.ars import ArsConfig, ArsEnv
    return ArsEnv(dataclasses.replace(ArsConfig(), **overrides))


def _nao(**overrides: Any) -> Any:
    import dataclasses

    from mjxbal.envs.nao import NaoConfig, NaoEnv
    return NaoEnv(dataclasses.replace(NaoConfig(), **overrides))


_REGISTRY["ars"] = _ars
_REGISTRY["nao"] = _nao
ROBOTS: tuple[str, ...] = tuple(_REGISTRY)


def make(name: str, **config: Any) -> Any:
    """Build the env of robot `name`; keyword arguments override its config fields,
    e.g. `make("ars", episode_time=3.0)`."""
    if name not in _REGISTRY:
        raise ValueError(f"unknown robot {name!r}; known: {', '.join(ROBOTS)}")
    return _REGISTRY[name](**config)


def __getattr__(name: str) -> Any:
    if name in ("PushParams", "State"):
        from mjxbal.envs import base
        return getattr(base, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = ["ROBOTS", "PushParams", "State", "make"]
