"""The episodes a clip shows: one cell of a finished sweep, evaluated again by the
sweep's own compiled code (its `SweepSpec.evaluate_cell`, with the cell's own key), with
the physics state recorded per control step, for every controller at once, and run on
past each episode's end so that a clip shows what the failure test saw coming."""
from __future__ import annotations

import dataclasses
import json
import os
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from mjxbal import command, robots
from mjxbal.loops import rollout
from mjxbal.runner import grid, saved
from mjxbal.runner.sweep import Grid

RUN_ON_S = 1.5   # s recorded past the sweep's own horizon, so a late failure is seen too


@dataclasses.dataclass
class Episode:
    """One controller's episode as drawn: per recorded step the time (s from the
    start), qpos, mocap poses and the push force on each body; how it ended."""

    label: str
    time: np.ndarray
    qpos: np.ndarray
    mocap_pos: np.ndarray
    mocap_quat: np.ndarray
    force: np.ndarray          # (steps, bodies, 3) N
    failed: bool
    end_time: float


@dataclasses.dataclass
class Sweep:
    """A finished sweep, as a clip needs it: the robot's spec rebuilt from the sweep's
    own settings, the settings, and what `sweep.npz` kept."""

    robot: str
    spec: Any
    settings: Any
    saved: saved.SavedSweep


def load(robot: str, json_path: str) -> Sweep:
    """The sweep written at `json_path` (with its sweep.npz); Refused if it is not
    `robot`'s, or has no sweep.npz (written by an older mjxbal)."""
    npz = os.path.join(os.path.dirname(json_path), "sweep.npz")
    with open(json_path) as f:
        payload = json.load(f)
    if payload.get("robot") != robot:
        raise command.Refused(f"{json_path} is a {payload.get('robot')!r} sweep, not {robot!r}")
    if not os.path.exists(npz):
        raise command.Refused(f"{npz} is missing (a sweep from an older mjxbal): run the "
                              f"sweep again")
    cls = robots.get(robot).sweep_settings
    meta = payload["meta"]
    fields = {f.name: f.default for f in dataclasses.fields(cls)}
    found = {k: tuple(meta[k]) if isinstance(v, tuple) else meta[k]
             for k, v in fields.items() if k in meta}
    settings = cls(**found).resolved()
    spec = robots.part(robot, "sweep").make_spec(settings)
    return Sweep(robot, spec, settings, saved.load(npz))


def episode_of(trace: Any, label: str, learner: int | None = None) -> Episode:
    """The drawable episode of a rollout recorded with `rollout.physics_frame` (row
    `learner` of a stacked trace): its end is where the trace says the episode ended,
    whether or not the recording ran on past it; a frame whose physics went non-finite
    repeats the last finite one."""
    take = (lambda x: np.asarray(x)) if learner is None else (lambda x: np.asarray(x)[learner])
    f = {k: take(v) for k, v in trace.frames.items()}
    finite = np.isfinite(f["qpos"]).all(axis=1)
    keep = np.maximum.accumulate(np.where(finite, np.arange(finite.size), 0))
    f = {k: v[keep] for k, v in f.items()}
    t = f["time"] - f["time"][0]
    end_step = int(take(trace.end_step))
    step_dt = float(t[1] - t[0]) if t.size > 1 else 0.0
    end = float(t[end_step]) if end_step < t.size else float(t[-1]) + step_dt
    return Episode(label, t, f["qpos"], f["mocap_pos"], f["mocap_quat"], f["force"],
                   bool(take(trace.failed) > 0.5), end)


def learners(sweep: Sweep, name: str) -> int:
    """How many learners controller `name` stacks (1 for a single controller)."""
    found = sweep.saved.survived[name]
    return found.shape[2] if found.ndim == 3 else 1


def survived(sweep: Sweep, name: str, learner: int) -> np.ndarray:
    """Controller `name`'s survival per cell (directions, impulses) as the sweep found it."""
    found = sweep.saved.survived[name]
    return (found[..., learner] if found.ndim == 3 else found) > 0.5


def _threshold_cell(a: np.ndarray, b: np.ndarray) -> int | None:
    """The impulse index to show for survival rows `a`, `b` (one direction): the better
    controller's largest impulse before its first failure, where the other fails; else
    the largest impulse where the two differ (a non-monotone response); None if never."""
    best = int(grid.first_failure(np.stack([a, b])).max()) - 1
    if best >= 0 and a[best] != b[best]:
        return best
    differ = np.flatnonzero(a != b)
    return int(differ[-1]) if differ.size else None


def cell(sweep: Sweep, direction: float, impulse: float | None, names: tuple[str, str],
         learner: int) -> tuple[int, float]:
    """(row, impulse) of the sweep's cell at `direction`: at `impulse`, or without it the
    largest impulse one controller survived (before its first fall) and the other did
    not. Refused off the grid."""
    s = sweep.saved
    d = np.flatnonzero(np.isclose(s.directions_deg, direction % 360.0))
    if not d.size:
        grid_deg = ", ".join(f"{x:g}" for x in s.directions_deg)
        raise command.Refused(f"--direction {direction:g} is not one of the sweep's: {grid_deg}")
    d = int(d[0])
    if impulse is None:
        j = _threshold_cell(*(survived(sweep, n, learner)[d] for n in names))
        if j is None:
            raise command.Refused(f"{names[0]} and {names[1]} survive the same pushes at "
                                  f"{direction:g}°: pass --impulse")
    else:
        found = np.flatnonzero(np.isclose(s.impulses, impulse))
        if not found.size:
            raise command.Refused(f"--impulse {impulse:g} is not on the sweep's grid "
                                  f"({s.impulses[0]:g}, {s.impulses[1 % len(s.impulses)]:g}, "
                                  f"... {s.impulses[-1]:g} N·s)")
        j = int(found[0])
    return d * len(s.impulses) + j, float(s.impulses[j])


def first_differing(sweep: Sweep, names: tuple[str, str], direction: float,
                    impulse: float | None, count: int) -> int:
    """The first learner (0-based) for which `cell` finds a push the two controllers
    end differently (at `impulse`, if given); learner 0 if none does."""
    for learner in range(count):
        try:
            row, _ = cell(sweep, direction, impulse, names, learner)
        except command.Refused:
            continue
        if impulse is None or len({bool(survived(sweep, n, learner).ravel()[row])
                                   for n in names}) == 2:
            return learner
    return 0


def replay(sweep: Sweep, row: int, names: tuple[str, str], learner: int) -> list[Episode]:
    """The two controllers `names` on the sweep's cell `row` (its push, key and index);
    a controller with a learner axis shows learner `learner`."""
    spec, g = sweep.spec, Grid.of(sweep.settings)
    task = jax.tree.map(lambda x: x[row], g.cells)
    with rollout.recording(rollout.physics_frame, past_end=True, extra_s=RUN_ON_S):
        fn = jax.jit(lambda sh, t, k, i: {n: spec.evaluate_cell(sh, t, k, i)[n] for n in names})
        traces = jax.device_get(fn(sweep.saved.shared, task, g.keys[row], jnp.int32(row)))
    out = []
    for name in names:
        stacked = np.ndim(traces[name].failed) > 0
        label = spec.labels.get(name, name)
        if stacked:
            count = np.shape(traces[name].failed)[0]
            label = f"{label.split(' (')[0]} (learner {learner + 1} of {count})"
        out.append(episode_of(traces[name], label, learner if stacked else None))
    return out
