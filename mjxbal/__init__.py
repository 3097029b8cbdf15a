"""mjxbal: balance and motor-skill controllers for five robots from five papers,
simulated in MuJoCo MJX and trained as pure JAX on the CPU.

`mjxbal.make(name, **config)` builds any registered env (`mjxbal.registry`).

On a machine without a display, importing mjxbal sets `MUJOCO_GL=egl` unless it is set
already: MuJoCo picks its GL back end once, when it is imported, and its default (GLFW)
cannot draw headless, so a clip (`mjxbal.render.trajectory`) would fail."""
import os
from typing import Any

if "DISPLAY" not in os.environ and "WAYLAND_DISPLAY" not in os.environ:
    os.environ.setdefault("MUJOCO_GL", "egl")

__version__ = "0.1.0"


def make(name: str, **config: Any) -> Any:
    """Env `name` ("ars", "nao", "arm", "arm_whiteboard", "darwin", "hoap2", ...) with
    its config's fields overridden by `config`; see `mjxbal.registry.make`."""
    from mjxbal import envs  # the stack check, then the registry

    return envs.make(name, **config)
