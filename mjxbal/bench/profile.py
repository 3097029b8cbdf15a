"""`python -m mjxbal.bench --profile`: where one physics step's time goes, stage by stage.

MJX: each stage of `mjxbal.physics.step` compiled and timed alone, vmapped over one
batch of worlds on one CPU device, fed the state the stages before it produce (so the
collision stage sees the worlds' contacts, the solver their rows). Native MuJoCo: its own
per-stage timers (`mjData.timer`, read through a `mjcb_time` callback) on one world on
one thread. Both sides work on the same worlds: by default the bench's recorded MJX
worlds (`bench.replay`: pushed, walking or falling under the robot's own controllers;
native replays each recorded control period, MJX takes one recorded period per world),
or with `--native hold` standing worlds (MJX settled under action 0, native under the
speed bench's PD hold). Both in microseconds per world-step, one device against one
thread: the ratio per stage is what the stage costs MJX against MuJoCo."""
from __future__ import annotations

import time
from typing import Any, Callable

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
from mujoco.mjx._src import collision_driver, constraint, sensor, smooth
from mujoco.mjx._src import forward as fwd
from mujoco.mjx._src.types import IntegratorType

from mjxbal import physics
from mjxbal.bench import ops, replay
from mjxbal.envs.contract import Env

Stage = Callable[[Any, Any], Any]


def _kinematics(m, d):
    return smooth.tendon(m, smooth.camlight(m, smooth.com_pos(m, smooth.kinematics(m, d))))


def _inertia(m, d):
    return smooth.factor_m(m, smooth.tendon_armature(m, smooth.crb(m, d)))


def _constraints(m, d):
    return smooth.transmission(m, constraint.make_constraint(m, d))


def _smooth_dynamics(m, d):
    d = sensor.sensor_vel(m, fwd.fwd_velocity(m, sensor.sensor_pos(m, d)))
    return fwd.fwd_acceleration(m, fwd.fwd_actuation(m, d))


def _solver(m, d):
    return sensor.sensor_acc(m, physics.solve(m, d)) if d._impl.efc_J.size else \
        d.replace(qacc=d.qacc_smooth)


def _integrator(m, d):
    return fwd.euler(m, d) if m.opt.integrator == IntegratorType.EULER else fwd.implicit(m, d)


# (MJX stage, the native timers that cover the same work)
STAGES: dict[str, tuple[Stage, tuple[str, ...]]] = {
    "kinematics": (_kinematics, ("POS_KINEMATICS",)),
    "inertia + factor": (_inertia, ("POS_INERTIA",)),
    "collision": (collision_driver.collision, ("POS_COLLISION",)),
    "constraint build": (_constraints, ("POS_MAKE", "POS_PROJECT")),
    "velocity, actuation, smooth acc": (_smooth_dynamics, ("VELOCITY", "ACTUATION")),
    "solver": (_solver, ("CONSTRAINT",)),
    "integrator": (_integrator, ("ADVANCE",)),
}


def _best_time(fn: Callable[[], Any], repeats: int) -> float:
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        jax.block_until_ready(fn())
        best = min(best, time.perf_counter() - t0)
    return best


def standing_batch(env: Env, batch: int, settle_steps: int = 10) -> Any:
    """`batch` worlds of `env` after `settle_steps` control steps of action 0 from its
    default task's start (standing, contacts made), as batched mjx Data."""
    task = env.default_task()
    keys = jax.random.split(jax.random.PRNGKey(0), batch)

    def settle(key):
        s = env.reset(key, task)
        s = jax.lax.fori_loop(0, settle_steps, lambda _, s: env.step(s, 0, task), s)
        return s.data

    return jax.jit(jax.vmap(settle))(keys)


def recorded_batch(env: Env, frames: dict, batch: int) -> Any:
    """`batch` worlds at recorded states (`bench.replay.record`; world i at control period
    i mod T of recorded episode i mod W, with the controls and forces MJX held over that
    period), as batched mjx Data: the bench's own work rather than a stance."""
    d = standing_batch(env, batch, settle_steps=0)
    i = np.arange(batch)
    t, w = i % (frames["qpos"].shape[0] - 1), i % frames["qpos"].shape[1]
    fields = {name: jnp.asarray(value.reshape(getattr(d, name).shape), getattr(d, name).dtype)
              for name, value in replay.period(frames, t, w).items()}
    return d.replace(**fields)


def _traced(m, stage: Stage, d):
    """`stage(m, d)` traced as the step traces it (`physics.tracing`)."""
    with physics.tracing(m):
        return stage(m, d)


def mjx_stages(env: Env, batch: int, repeats: int = 5, frames: dict | None = None
               ) -> tuple[dict[str, float], list[dict[str, Any]]]:
    """Microseconds per world-step of each MJX stage (and the whole step, "step"),
    vmapped over `batch` worlds on the default device (recorded ones with `frames`, else
    standing), each compiled and timed alone; and the whole step's heaviest XLA ops
    (`bench.ops.heaviest`)."""
    m = env.model
    d = standing_batch(env, batch) if frames is None else recorded_batch(env, frames, batch)
    out = {"env step / substeps": _env_step(env, d, repeats)}
    for name, (stage, _) in STAGES.items():
        run = jax.jit(jax.vmap(lambda d, stage=stage: _traced(m, stage, d)))
        nxt = jax.block_until_ready(run(d))
        out[name] = _best_time(lambda run=run, d=d: run(d), repeats) / batch * 1e6
        d = nxt
    whole = jax.jit(jax.vmap(lambda d: physics.step(m, d))).lower(d).compile()
    jax.block_until_ready(whole(d))
    out["step"] = _best_time(lambda: whole(d), repeats) / batch * 1e6
    return out, ops.heaviest(whole, (d,), per=batch)


def _env_step(env: Env, d: Any, repeats: int) -> float:
    """Microseconds per physics step of the env's whole control step (its substeps,
    push, controller, features and reward) from the batch of worlds `d` the stages start
    from (the env's own state beside the physics as at its reset), action 0."""
    task = env.default_task()
    batch = d.qpos.shape[0]
    keys = jax.random.split(jax.random.PRNGKey(0), batch)
    states = jax.jit(jax.vmap(lambda k: env.reset(k, task)))(keys).replace(data=d)
    run = jax.jit(jax.vmap(lambda s: env.step(s, 0, task)))
    jax.block_until_ready(run(states))
    return _best_time(lambda: run(states), repeats) / (batch * env.n_substeps) * 1e6


def _periods(model: mujoco.MjModel, data: mujoco.MjData, frames: dict | None,
             n_control: int) -> Any:
    """Sets `data` up for each control period in turn (a generator): from the reset
    pose under the speed bench's PD hold, or with `frames` every recorded episode's
    periods, each from the state MJX reached, with the controls and forces MJX held."""
    mujoco.mj_resetData(model, data)   # (it also clears the timers)
    if frames is None:
        from mjxbal.bench.native import pd_hold

        hold = pd_hold(model)
        for _ in range(n_control):
            data.ctrl[:] = hold(data.qpos[None], data.qvel[None])[0]
            yield
        return
    for w in range(frames["qpos"].shape[1]):
        for t in range(n_control):
            for name, value in replay.period(frames, t, w).items():
                now = getattr(data, name)
                now[:] = value.reshape(now.shape)
            yield


def native_stages(model: mujoco.MjModel, n_control: int, n_substeps: int,
                  frames: dict | None = None) -> dict[str, float]:
    """Microseconds per step of each stage by MuJoCo's own timers, one world, one
    thread, over `_periods`; "step" is the stepping timed without the timers' callback
    (which costs a few microseconds per step itself), "step_timed" the step by the same
    timers as the stages (the stages nest inside it)."""
    data = mujoco.MjData(model)

    def run() -> tuple[float, int]:
        seconds, steps = 0.0, 0
        for _ in _periods(model, data, frames, n_control):
            t0 = time.perf_counter()
            mujoco.mj_step(model, data, nstep=n_substeps)
            seconds += time.perf_counter() - t0
            steps += n_substeps
        return seconds, steps

    plain, steps = run()
    old = mujoco.get_mjcb_time()
    mujoco.set_mjcb_time(time.perf_counter)
    try:
        run()
    finally:
        mujoco.set_mjcb_time(old)
    timer = lambda n: data.timer[int(getattr(mujoco.mjtTimer, "mjTIMER_" + n))].duration  # noqa: E731
    out = {name: sum(timer(t) for t in timers) / steps * 1e6
           for name, (_, timers) in STAGES.items()}
    out["step"] = plain / steps * 1e6
    out["step_timed"] = timer("STEP") / steps * 1e6
    return out


def table(robot: str, batch: int, mjx: dict[str, float], native: dict[str, float],
          worlds: str = "standing") -> str:
    """The profile as printed: per stage MJX and native µs per world-step, their ratio
    and the stage's share of the MJX step."""
    lines = [f"{robot}: one physics step by stage, µs per world-step, {worlds} worlds "
             f"(MJX: one CPU device, vmapped over {batch} worlds; native: one world on one "
             "thread, its own timers)",
             f"{'stage':<34}{'MJX':>9}{'native':>9}{'MJX/native':>11}{'MJX share':>10}"]
    stages_total = sum(mjx[k] for k in STAGES)
    for name in STAGES:
        lines.append(f"{name:<34}{mjx[name]:>9.2f}{native[name]:>9.2f}"
                     f"{mjx[name] / max(native[name], 1e-9):>11.1f}{mjx[name] / stages_total:>10.0%}")
    lines.append(f"{'(stages alone, summed)':<34}{stages_total:>9.2f}"
                 f"{sum(native[k] for k in STAGES):>9.2f}")
    lines.append(f"{'whole step, one program':<34}{mjx['step']:>9.2f}{native['step']:>9.2f}"
                 f"{mjx['step'] / max(native['step'], 1e-9):>11.1f}")
    lines.append(f"{'env step / substeps':<34}{mjx['env step / substeps']:>9.2f}")
    return "\n".join(lines)


def profile(robot: str, env: Env, batch: int, n_control: int,
            frames: dict | None = None) -> dict[str, Any]:
    """Both profiles of `robot`'s env at `batch` (on the recorded worlds `frames`, else
    standing), as a JSON-ready dict with the tables: the stages beside native MuJoCo's,
    then the MJX step's heaviest XLA ops."""
    mjx, heavy = mjx_stages(env, batch, frames=frames)
    native = native_stages(env.mj_model, n_control, env.n_substeps, frames)
    ops_title = (f"{robot}: the whole MJX step's heaviest XLA ops, µs per world-step "
                 f"({batch} worlds, one CPU device; a loop counts its body's ops too)")
    worlds = "standing" if frames is None else "recorded"
    return {"robot": robot, "batch": batch, "worlds": worlds,
            "mjx_us": {k: round(v, 3) for k, v in mjx.items()},
            "native_us": {k: round(v, 3) for k, v in native.items()},
            "heaviest_ops": [{**r, "us": round(r["us"], 3)} for r in heavy],
            "table": table(robot, batch, mjx, native, worlds) + "\n\n" + ops.table(ops_title, heavy)}
