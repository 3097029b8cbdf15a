"""Native MuJoCo stepping of many worlds with `mujoco.batch.Batch`, the speed baseline.

The worlds run the same MJCF, timestep and substeps as the MJX env, standing under a
joint-space PD hold computed in numpy once per control step, or with position servos
holding the start pose (so that contacts and constraint counts match a standing robot),
with the push pulse off.
"""
from __future__ import annotations

import time
from typing import Callable

import mujoco
import numpy as np
from mujoco import batch as mjbatch

from mjxbal.devices import host_cores


def threads() -> int:
    """Native threads: one per core this process may use."""
    return host_cores()


def pd_hold(model: mujoco.MjModel) -> Callable[[np.ndarray, np.ndarray], np.ndarray]:
    """ctrl (worlds, nu) from qpos, qvel (worlds, ...): position servos (affine bias)
    hold their joint's start angle by themselves; torque motors get a PD hold of it."""
    jnt = model.actuator_trnid[:, 0]
    qadr, vadr = model.jnt_qposadr[jnt], model.jnt_dofadr[jnt]
    q0 = model.qpos0[qadr]
    lo, hi = model.actuator_ctrlrange[:, 0], model.actuator_ctrlrange[:, 1]
    kp, kd = 400.0, 40.0
    servo = model.actuator_biastype == mujoco.mjtBias.mjBIAS_AFFINE

    def ctrl(qpos: np.ndarray, qvel: np.ndarray) -> np.ndarray:
        torque = -kp * (qpos[:, qadr] - q0) - kd * qvel[:, vadr]
        return np.clip(np.where(servo, q0, torque), lo, hi)

    return ctrl


def steps_per_second(model: mujoco.MjModel, nsim: int, n_control: int, n_substeps: int,
                     nthread: int = 0) -> tuple[float, float]:
    """Physics steps per second over `nsim` worlds for `n_control` control periods of
    `n_substeps` physics steps each; returns (steps/s, seconds)."""
    nthread = nthread or threads()
    b = mjbatch.Batch(model, nsim, nthread=nthread, persistent=True)
    b.reset()
    qpos, qvel, ctrl = b.bind("qpos"), b.bind("qvel"), b.bind("ctrl")
    hold = pd_hold(model)
    t0 = time.perf_counter()
    for _ in range(n_control):
        ctrl[:] = hold(qpos, qvel)
        b.step(nstep=n_substeps)
    seconds = time.perf_counter() - t0
    return nsim * n_control * n_substeps / seconds, seconds
