"""Clips: every robot's model is drawn frame by frame with its push arrow and written as
a GIF and an MP4; bad input gets one line and exit code 2 before anything heavy runs.
(The end-to-end clip, replayed by the sweep's compiled code, is in test_sweep_cli.py.)"""
import os
import subprocess
import sys

import numpy as np
import pytest

from mjxbal import envs  # MUJOCO_GL=egl: conftest.py
from mjxbal.render import frames, video
from mjxbal.render.episode import Episode

ROBOTS = ("ars", "nao", "arm", "darwin", "hoap2")
N = 10
PUSHED = range(2, 5)   # the frames during which the push acts


def scripted(model, failed: bool) -> Episode:
    """Ten states: the model's rest pose, its root sliding and every hinge turning, a
    push on the root body (the first link of a fixed base) during frames 2-4."""
    qpos = np.repeat(model.qpos0[None], N, 0).astype(np.float64)
    hinges = [int(model.jnt_qposadr[j]) for j in range(model.njnt)
              if model.jnt_type[j] == 3]
    free = [int(model.jnt_qposadr[j]) for j in range(model.njnt) if model.jnt_type[j] == 0]
    k = np.arange(N)[:, None]
    qpos[:, hinges] += 0.06 * k
    for adr in free:
        qpos[:, adr] += 0.03 * k[:, 0]
    force = np.zeros((N, model.nbody, 3))
    force[list(PUSHED), frames._root_body(model) or 1] = (0.0, 50.0, 0.0)
    time = np.arange(N) * 0.04
    return Episode("scripted", time, qpos, np.zeros((N, model.nmocap, 3)),
                   np.tile([1.0, 0, 0, 0], (N, model.nmocap, 1)), force, failed,
                   float(time[-1]) if not failed else 0.2)


def red_pixels(img: np.ndarray) -> int:
    """Bright red pixels in the panels (the caption's red text left out)."""
    img = img[frames.CAPTION_H:-frames.LABEL_H]
    r, g, b = (img[..., i].astype(int) for i in range(3))
    return int(((r > 150) & (g < 60) & (b < 60)).sum())


@pytest.fixture(scope="module")
def models():
    return {r: envs.make(r).mj_model for r in ROBOTS}


@pytest.mark.parametrize("robot", ROBOTS)
def test_each_robot_is_drawn_with_its_push(robot, models, tmp_path):
    model = models[robot]
    eps = [scripted(model, False), scripted(model, True)]
    shots = frames.clip(model, eps, 90.0, f"{robot} test", 25.0, (160, 128), max_frames=N)
    assert len(shots) == N
    assert shots[0].shape == (frames.CAPTION_H + 128 + frames.LABEL_H, 320, 3)
    assert np.abs(shots[0].astype(int) - shots[-1].astype(int)).mean() > 0.5, "it moves"
    arrows = [red_pixels(shots[i]) for i in range(N)]
    assert min(arrows[i] for i in PUSHED) > 20 + max(arrows[i] for i in (0, 6, 9)), arrows
    path = tmp_path / f"{robot}.gif"
    video.write(str(path), shots, 25.0)
    back = video.read(str(path))
    assert len(back) == N and np.abs(back[0].astype(int) - back[-1].astype(int)).mean() > 0.5


def test_mp4_is_written_and_reads_back(models, tmp_path):
    model = models["ars"]
    shots = frames.clip(model, [scripted(model, False)], 0.0, "mp4", 25.0, (160, 128), N)
    path = tmp_path / "clip.mp4"
    video.write(str(path), shots, 25.0)
    back = video.read(str(path))
    assert len(back) == N and back[0].shape == shots[0].shape
    assert not [f for f in os.listdir(tmp_path) if f.startswith(".tmp-")]


def test_the_clip_shows_the_threshold_push():
    """Without --impulse: the better controller's last impulse before its first fall,
    where the other falls; a non-monotone late survival is not taken for it."""
    from mjxbal.render.episode import _threshold_cell
    base, learned = np.array([1, 1, 0, 0, 0, 1]), np.array([1, 1, 1, 0, 0, 0])
    assert _threshold_cell(base, learned) == 2
    assert _threshold_cell(np.ones(4, bool), np.ones(4, bool)) is None
    assert _threshold_cell(np.array([1, 0, 0, 1]), np.array([1, 0, 0, 0])) == 3


def run_render(*args, env=None):
    return subprocess.run([sys.executable, "-m", "mjxbal.render", *args], capture_output=True,
                          text=True, timeout=120, env={**os.environ, **(env or {})})


@pytest.mark.parametrize("args", [
    ["--robot", "nosuchbot", "--direction", "0"],
    ["--robot", "arm", "--direction", "0"],                      # no push sweep
    ["--direction", "0", "--from", "/nonexistent/sweep.json"],
    ["--impulse", "3"],                                          # no --direction
    ["--direction", "0", "--impulse", "-1"],
    ["--direction", "0", "--size", "big"],
    ["--direction", "0", "--out", "clip.avi"],
    ["--direction", "0", "--learner", "0"],
])
def test_bad_input_is_one_line_and_exit_2(args, tmp_path):
    sweep = tmp_path / "sweep.json"
    sweep.write_text("{}")
    if "--from" not in args:
        args = args + ["--from", str(sweep)]
    r = run_render(*args)
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert r.returncode == 2 and len(lines) == 1 and "error:" in lines[0], r.stderr


def test_no_gl_names_mujoco_gl(tmp_path):
    sweep = tmp_path / "sweep.json"
    sweep.write_text("{}")
    r = run_render("--direction", "0", "--from", str(sweep), env={"MUJOCO_GL": "osmesa"})
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert r.returncode == 2 and len(lines) == 1 and "MUJOCO_GL" in lines[0], r.stderr


def test_mujoco_imported_before_the_gl_choice_is_named():
    """Headless, `import mjxbal` chooses EGL before mujoco reads MUJOCO_GL; mujoco
    imported first has taken GLFW, which the check says in one line instead of the GL
    library's fatal error."""
    code = ("import mujoco, mjxbal; from mjxbal.render import gl; print(gl.gl_problem())")
    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "DISPLAY", "WAYLAND_DISPLAY")}
    first = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                           text=True, timeout=120)
    assert "mujoco was imported with the glfw GL back end" in first.stdout, first.stderr
    after = subprocess.run([sys.executable, "-c", code.replace("mujoco, mjxbal", "mjxbal, mujoco")],
                           env=env, capture_output=True, text=True, timeout=120)
    assert after.returncode == 0 and after.stdout.strip() == "", after.stderr


def test_trajectory_draws_a_rollout_past_its_end(models, tmp_path):
    """`render.trajectory` draws a recorded rollout whole, the panel still moving after
    the failure test fired (the run-on recording), and refuses a trace without frames."""
    import types

    import jax.numpy as jnp

    from mjxbal.loops.rollout import Trace
    from mjxbal.render import trajectory

    model = models["ars"]
    ep = scripted(model, True)
    frames_ = {"time": ep.time, "qpos": ep.qpos, "mocap_pos": ep.mocap_pos,
               "mocap_quat": ep.mocap_quat, "force": ep.force}
    trace = Trace(end_step=jnp.int32(3), failed=jnp.float32(1), nonfinite=jnp.float32(0),
                  episode_return=jnp.float32(0), metrics={}, frames=frames_)
    env = types.SimpleNamespace(mj_model=model, name="ars")
    shots = trajectory(env, trace, str(tmp_path / "run.gif"), fps=25.0, size=(160, 128))
    assert len(shots) == N and len(video.read(str(tmp_path / "run.gif"))) == N
    after = [np.abs(shots[i].astype(int) - shots[i + 1].astype(int)).mean() for i in (5, 7)]
    assert min(after) > 0.1, "the robot moves on after the failure test fired"
    with pytest.raises(ValueError, match="keep_frames"):
        trajectory(env, trace.replace(frames=None))
