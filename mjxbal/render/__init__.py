"""Clips: `python -m mjxbal.render` draws one push of a finished sweep, two controllers
side by side; `trajectory(env, trace, path)` draws any rollout recorded with
`rollout(..., keep_frames=True)`. Importing this package loads no GL (the command line
checks its flags first); `trajectory` loads on first use."""
from typing import Any


def __getattr__(name: str) -> Any:
    if name == "trajectory":
        from mjxbal.render.rollout_clip import trajectory
        return trajectory
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

