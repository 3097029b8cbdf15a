"""Native MuJoCo doing the MJX side's work: each control step of recorded MJX episodes
replayed from the state MJX reached, with the controls and applied forces MJX set.

The PD hold of `bench.native` keeps worlds standing still (and lets a heavy robot such
as `hoap2` fall through the floor, solving no contacts), while MJX's worlds are pushed,
walk or fall under each robot's own controllers. Here native starts every control
period at the state MJX's episode was in (qpos, qvel, act, mocap poses), holds the
controls and applied forces MJX had at that period's end (the push and the hand force
included; a controller that sets its torques every physics step, as `hoap2`'s does, is
held at its last value for the period), and steps the period's physics steps. Only the
stepping is timed. The state is set again each period, so round-off between the two
engines cannot grow into another trajectory.
"""
from __future__ import annotations

import time
from typing import Any

import mujoco
import numpy as np
from mujoco import batch as mjbatch

from mjxbal import robots
from mjxbal.bench.native import threads

RECORD_WORLDS = 256   # distinct recorded episodes; a larger batch repeats them in turn
STATE = ("qpos", "qvel", "act", "mocap_pos", "mocap_quat")   # at each period's start
HELD = ("ctrl", "xfrc_applied")                                # as MJX set them last


def frame(state: Any) -> dict:
    """What the replay sets from one recorded state (`STATE` and `HELD`)."""
    d = state.data
    return {name: getattr(d, name) for name in STATE + HELD}


def record(robot: str, n_control: int, worlds: int = RECORD_WORLDS, seed: int = 0) -> dict:
    """The states before each of `n_control` + 1 control steps of `worlds` of the robot's
    bench worlds (its bench module's `replayed`), float64 arrays (n_control + 1, worlds,
    ...)."""
    import jax

    part = robots.part(robot, "bench")
    _, env = part.training_loop(worlds, n_control + 1, worlds, 1)

    def frames(key):
        return part.replayed(env, key, n_control + 1, frame)

    keys = jax.random.split(jax.random.PRNGKey(seed), worlds)
    out = jax.jit(jax.vmap(frames, out_axes=1))(keys)
    return {k: np.asarray(v, np.float64) for k, v in out.items()}


def period(frames: dict, t: Any, rows: Any) -> dict:
    """What the replay sets for recorded period `t` of recorded episodes `rows` (indices,
    or index arrays paired element by element): the state at the period's start
    (`STATE`) and the controls and forces MJX held over it (`HELD`, from frame t + 1);
    fields the model lacks (no mocap bodies) left out."""
    return {name: frames[name][t + 1 if name in HELD else t, rows]
            for name in STATE + HELD if frames[name].size}


def _set_period(b: mjbatch.Batch, frames: dict, t: int, rows: np.ndarray) -> None:
    """Every world at recorded state `t` (world i from recorded episode `rows[i]`), with
    the controls and applied forces MJX held at the end of that period."""
    for name, value in period(frames, t, rows).items():
        view = b.bind(name)
        view[:] = value.reshape(view.shape)


def steps_per_second(model: mujoco.MjModel, frames: dict, nsim: int, n_control: int,
                     n_substeps: int, nthread: int = 0) -> tuple[float, float]:
    """Physics steps per second of `nsim` worlds replaying `n_control` recorded control
    periods of `n_substeps` physics steps (world i replays recorded episode i mod the
    recorded count); returns (steps/s, seconds of stepping)."""
    recorded = frames["qpos"].shape[0] - 1
    if n_control > recorded:
        raise ValueError(f"{n_control} control steps asked of a {recorded}-step recording")
    rows = np.arange(nsim) % frames["qpos"].shape[1]
    b = mjbatch.Batch(model, nsim, nthread=nthread or threads(), persistent=True)
    b.reset()
    seconds = 0.0
    for t in range(n_control):
        _set_period(b, frames, t, rows)
        t0 = time.perf_counter()
        b.step(nstep=n_substeps)
        seconds += time.perf_counter() - t0
    return nsim * n_control * n_substeps / seconds, seconds


def reached(model: mujoco.MjModel, frames: dict, n_substeps: int, t: int) -> np.ndarray:
    """qpos native reaches from recorded state `t` over one control period, per
    recorded world (what `frames["qpos"][t + 1]` says MJX reached)."""
    worlds = frames["qpos"].shape[1]
    b = mjbatch.Batch(model, worlds, nthread=threads(), persistent=True)
    b.reset()
    _set_period(b, frames, t, np.arange(worlds))
    b.step(nstep=n_substeps)
    return np.array(b.bind("qpos"))
