"""Whether MuJoCo can draw here, asked before any clip is made: the GL back end is
probed in a child process (one that cannot start may abort its process rather than
raise), and what to set when it cannot is said in one line."""
from __future__ import annotations

import os

GL_HINT = ("set MUJOCO_GL=egl (a GPU driver or Mesa's EGL) or MUJOCO_GL=osmesa "
           "(Mesa's software renderer)")


PROBE = ("import mujoco; m = mujoco.MjModel.from_xml_string('<mujoco/>'); "
         "r = mujoco.Renderer(m, 16, 16); r.update_scene(mujoco.MjData(m)); r.render()")


def gl_problem() -> str:
    """Why MuJoCo cannot draw here (one line naming MUJOCO_GL), or "" if it can. The
    probe runs in a child process: a GL back end that cannot start may abort its process
    rather than raise."""
    import subprocess
    import sys

    if "DISPLAY" not in os.environ and "WAYLAND_DISPLAY" not in os.environ:
        os.environ.setdefault("MUJOCO_GL", "egl")
    backend = os.environ.get("MUJOCO_GL", "glfw")
    try:
        probe = subprocess.run([sys.executable, "-c", PROBE], capture_output=True, text=True,
                               timeout=60)
    except subprocess.TimeoutExpired:
        return f"cannot draw with MUJOCO_GL={backend} (no GL context within 60 s); {GL_HINT}"
    if probe.returncode == 0:
        return in_process_problem(backend)
    lines = [ln for ln in probe.stderr.strip().splitlines() if ln.strip()]
    reason = lines[-1].strip() if lines else f"exit code {probe.returncode}"
    return f"cannot draw with MUJOCO_GL={backend} ({reason[:160]}); {GL_HINT}"


def in_process_problem(backend: str) -> str:
    """Why this process cannot draw although a child could: MuJoCo, imported before
    MUJOCO_GL was set, took another back end (it reads the variable once, on import)."""
    import sys

    mujoco = sys.modules.get("mujoco")
    context = getattr(mujoco, "GLContext", None) if mujoco else None
    taken = getattr(context, "__module__", "").rpartition(".")[2]
    if backend.lower() not in ("egl", "osmesa") or taken in ("", backend.lower()):
        return ""   # a headless back end asked for and another taken is the case here
    return (f"cannot draw in this process: mujoco was imported with the {taken} GL back end "
            f"before MUJOCO_GL={backend} was set; set MUJOCO_GL before importing mujoco "
            f"(importing mjxbal first does it where there is no display)")
