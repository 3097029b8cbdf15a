"""The `hoap2` study (SPEC section 5): the paper's three phases and its balance claim.

1. Teaching: four demonstrations (`demos`), the teacher's force on the hand pulling the
   sponge along a path on the board while pressing, the arm compliant, the lower body
   balancing (ankle + hip); each recorded as the sponge's position and the board's
   normal force in the board's frame, resampled to `samples` points.
2. Learning: a mixture of K PD attractors per demonstration for the position (3-D) and
   for the force (1-D), and the trajectory each model retrieves.
3. Reproduction: each retrieved trajectory run by hybrid position/force control; the
   force the hand exerts is estimated from the feet and compared with the true one.

And the pulls: a steady force on the hand growing at `pull_rate` N/s in each of
`directions`, ankle strategy alone against ankle + hip, until the robot falls.
Every simulation is a vmapped MJX rollout in checkpointed blocks.
"""
from __future__ import annotations

import dataclasses
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from mjxbal import envs
from mjxbal.agents import pd_mixture
from mjxbal.agents.pd_mixture import PDMixtureConfig
from mjxbal.batching import sharded_vmap
from mjxbal.envs.hoap2.env import Hoap2Env, Hoap2Task
from mjxbal.loops.rollout import constant, rollout
from mjxbal.robots.hoap2 import demos
from mjxbal.robots.hoap2.settings import Hoap2StudySettings
from mjxbal.runner.pieces import Runner

BOARD = (0.185, -0.13, 0.33, 0.0)   # the board's face, 7 mm ahead of the sponge in the stance
SETTLE_S = 0.5                      # recorded after the longest demonstration ends


def episodes(runner: Runner, name: str, env: Hoap2Env, tasks: Hoap2Task, hips: np.ndarray,
             chunk: int, devices: int) -> Any:
    """One `env.max_steps` episode per task, the balance chosen by its row of `hips` (the
    env's action: 0 ankle strategy alone, 1 ankle + hip), with per-step observations
    (numpy)."""
    def block(shared, task, hip):
        del shared
        run = lambda t, h: rollout(env, constant(h), jax.random.PRNGKey(0), t,  # noqa: E731
                                   env.max_steps, keep_steps=True)
        return sharded_vmap(run, chunk, devices)(task, hip)

    rows = (tasks, jnp.asarray(hips, jnp.int32))
    return runner.blocks(name, f"{name} block", block, jnp.zeros(()), rows,
                         max(chunk, 1) * 4, env.max_steps)


def stack_tasks(paths: np.ndarray, forces: np.ndarray, durations: np.ndarray) -> Hoap2Task:
    """A batch of board tasks (one per path) with the study's board."""
    n = paths.shape[0]
    return jax.vmap(lambda p, f, d: Hoap2Task.make(board=BOARD, path=p, force=f,
                                                   duration=d))(
        jnp.asarray(paths, jnp.float32), jnp.asarray(forces, jnp.float32),
        jnp.asarray(durations, jnp.float32).reshape(n))


def resample(obs: np.ndarray, dt: float, duration: float, samples: int
             ) -> tuple[np.ndarray, np.ndarray]:
    """Times (samples,) over [0, duration] and the observations (samples, obs) there
    (obs[k] is the state after k control steps)."""
    t = np.linspace(0.0, duration, samples)
    steps = np.arange(obs.shape[0]) * dt
    return t, np.stack([np.interp(t, steps, obs[:, j]) for j in range(obs.shape[1])], 1)


def teach(s: Hoap2StudySettings, runner: Runner) -> dict[str, Any]:
    """The four demonstrations, simulated and recorded."""
    intended = [demos.path(n) for n in demos.NAMES]
    durations = np.array([d for _, _, d in intended])
    env = envs.make("hoap2_teach", episode_time=durations.max() + SETTLE_S)
    tasks = stack_tasks(np.stack([p for p, _, _ in intended]),
                        np.stack([f for _, f, _ in intended]), durations)
    runner.log(f"teaching: {len(intended)} demonstrations ({env.max_steps} steps each)")
    trace = episodes(runner, "teach", env, tasks, np.ones(len(intended)), s.chunk, s.devices)
    records = [resample(trace.obs[i], env.dt, durations[i], s.samples)
               for i in range(len(intended))]
    return {"names": list(demos.NAMES), "durations": durations,
            "intended": np.stack([p for p, _, _ in intended]),
            "intended_force": np.stack([f for _, f, _ in intended]),
            "t": np.stack([r[0] for r in records]), "record": np.stack([r[1] for r in records]),
            "failed": trace.failed, "peak_hip_weight": trace.metrics["peak_hip_weight"],
            "control_dt": env.dt}


def learn(s: Hoap2StudySettings, taught: dict[str, Any]) -> dict[str, Any]:
    """The PD-attractor models of position and force, and what each retrieves."""
    config = PDMixtureConfig(components=s.components)
    t = jnp.asarray(taught["t"], jnp.float32)
    rec = jnp.asarray(taught["record"], jnp.float32)

    def encode(tt, x):
        xd, xdd = pd_mixture.derivatives(tt, x)
        model = pd_mixture.fit(config, tt, x, xd, xdd)
        out, out_d, _ = pd_mixture.reproduce(model, tt, x[0], xd[0])
        return out, out_d

    both = jax.jit(jax.vmap(lambda tt, r: (encode(tt, r[:, :3]), encode(tt, r[:, 3:4]),
                                           pd_mixture.derivatives(tt, r[:, :3]))))
    (x, xd), (f, _), (rec_d, rec_dd) = both(t, rec)
    return {"position": np.asarray(x), "velocity": np.asarray(xd),
            "force": np.asarray(f)[..., 0], "record_velocity": np.asarray(rec_d),
            "record_acceleration": np.asarray(rec_dd)}


def reproduce(s: Hoap2StudySettings, runner: Runner, taught: dict[str, Any],
              learned: dict[str, Any]) -> dict[str, Any]:
    """Each retrieved trajectory run on the robot by hybrid position/force control."""
    durations = taught["durations"]
    env = envs.make("hoap2_reproduce", episode_time=durations.max() + SETTLE_S)
    tasks = stack_tasks(learned["position"], learned["force"], durations)
    runner.log(f"reproduction: {len(durations)} trajectories")
    trace = episodes(runner, "reproduce", env, tasks, np.zeros(len(durations)), s.chunk,
                     s.devices)
    return {"obs": trace.obs, "end_step": trace.end_step, "failed": trace.failed,
            "control_dt": env.dt}


def pulls(s: Hoap2StudySettings, runner: Runner) -> dict[str, Any]:
    """A growing pull on the hand per direction, ankle strategy alone and with the hip."""
    env = envs.make("hoap2", episode_time=s.max_pull_time)
    angle = np.repeat(np.arange(s.directions) * 2 * np.pi / s.directions, 2)
    hip = np.tile([0.0, 1.0], s.directions)
    rate = s.pull_rate * np.stack([np.cos(angle), np.sin(angle), np.zeros_like(angle)], 1)
    tasks = jax.vmap(lambda p: Hoap2Task.make(pull=p))(jnp.asarray(rate, jnp.float32))
    runner.log(f"pulls: {s.directions} directions, ankle alone and ankle + hip")
    trace = episodes(runner, "pull", env, tasks, hip, s.chunk, s.devices)
    held = trace.end_step * env.dt * s.pull_rate
    return {"direction_deg": np.degrees(angle[::2]), "ankle": held[0::2], "ankle_hip": held[1::2],
            "ankle_fell": trace.failed[0::2], "ankle_hip_fell": trace.failed[1::2],
            "peak_hip_weight": trace.metrics["peak_hip_weight"][1::2],
            "limit": s.pull_rate * s.max_pull_time}


def run(s: Hoap2StudySettings, runner: Runner) -> dict[str, Any]:
    """Everything the figures and the JSON report need (numpy)."""
    out: dict[str, Any] = {"settings": dataclasses.asdict(s), "board": list(BOARD)}
    if "teaching" in s.parts:
        out["teaching"] = taught = teach(s, runner)
        out["learning"] = learned = learn(s, taught)
        out["reproduction"] = reproduce(s, runner, taught, learned)
    if "pulls" in s.parts:
        out["pulls"] = pulls(s, runner)
    return out
