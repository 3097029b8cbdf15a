"""mjxbal: balance and motor-skill controllers for five robots from five papers,
simulated in MuJoCo MJX and trained as pure JAX on the CPU.

`mjxbal.make(name, **config)` builds any registered env (`mjxbal.registry`)."""
from typing import Any

__version__ = "0.1.0"


def make(name: str, **config: Any) -> Any:
    """Env `name` ("ars", "nao", "arm", "arm_whiteboard", "darwin", "hoap2", ...) with
    its config's fields overridden by `config`; see `mjxbal.registry.make`."""
    from mjxbal import envs  # the stack check, then the registry

    return envs.make(name, **config)
