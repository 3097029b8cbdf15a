"""Any rollout drawn: the frames (or an MP4 / GIF) of a `rollout(..., keep_frames=True)`
trace, by the same painter as the sweep's clips, for research code of one's own."""
from __future__ import annotations

from typing import Any

import numpy as np

from mjxbal.render.episode import episode_of
from mjxbal.render.frames import clip
from mjxbal.render.gl import gl_problem
from mjxbal.render.video import FORMATS, write


def trajectory(env: Any, trace: Any, path: str | None = None, fps: float = 30.0,
               size: tuple[int, int] = (480, 360), direction_deg: float = 0.0,
               title: str | None = None, row: int | None = None) -> list[np.ndarray]:
    """The frames (height, width, 3 uint8) of `trace`'s recorded episode on `env`'s model,
    at `fps` over the whole recording, the camera side-on to `direction_deg`; written to
    `path` too when given (.mp4 or .gif). `row` picks one episode of a vmapped trace.
    ValueError for a trace recorded without frames; RuntimeError when GL cannot draw."""
    if trace.frames is None or "qpos" not in trace.frames:
        raise ValueError("the trace has no frames: record it with "
                         "rollout(..., keep_frames=True)")
    stacked = np.ndim(trace.failed) > 0
    if stacked and row is None:
        raise ValueError(f"the trace holds {np.shape(trace.failed)[0]} episodes: pick one "
                         "with row=")
    if path is not None and not path.lower().endswith(FORMATS):
        raise ValueError(f"{path}: a clip is written as {' or '.join(FORMATS)}")
    problem = gl_problem()
    if problem:
        raise RuntimeError(problem)
    ep = episode_of(trace, getattr(env, "name", "episode"), row if stacked else None)
    shots = clip(env.mj_model, [ep], direction_deg, title or ep.label, fps, size,
                 hold=float("inf"))
    if path is not None:
        write(path, shots, fps)
    return shots
