"""The `hoap2` study (SPEC section 5): the paper's three phases and its balance claim,
each ambiguous reading of the reproduction controller measured side by side.

0. The board's pose: the hand touches three marks on each board (the teacher guiding
   it), and the pose is computed from the three points (`arm.board_from_touches`); every
   controller and every record then uses that estimate, the board stands where it is.
1. Teaching: four demonstrations (`demos`) on the taught board, the teacher's force on
   the hand pulling the sponge along a path while pressing, the arm compliant, the lower
   body balancing (ankle + hip by Reaction Null Space, as in the paper's demonstration
   phase; the touches too); each recorded as the sponge's position and the board's
   normal force in the board's (estimated) frame, resampled to `samples` points; a
   demonstration during which the robot fell is kept up to 0.5 s before the fall.
2. Learning: a mixture of K PD attractors per demonstration for the position (3-D) and
   for the force (1-D), and the trajectory each model retrieves.
3. Reproduction: each retrieved trajectory run by hybrid position/force control
   (`envs.hoap2.reproduce`) on the taught board and on boards moved and turned
   (`BOARDS`); the force the hand exerts is estimated from the feet.

A reading (`READINGS`) changes the force controller or the demonstrations' speed; every
field it changes is an array of the tasks, so all readings run as rows of the same
programs (those that change the lower body or its strategy while taught run as groups
of their own). And the pulls: a steady force on the hand growing at `pull_rate` N/s in each
of `directions`, ankle strategy alone against ankle + hip, until the robot falls.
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
from mjxbal.batching import sharded_vmap, stack_trees
from mjxbal.envs.hoap2 import arm as hoap2_arm
from mjxbal.envs.hoap2.balance import BalanceGains
from mjxbal.envs.hoap2.env import Hoap2Env, Hoap2Task
from mjxbal.envs.hoap2.reproduce import ForceControl
from mjxbal.loops.rollout import constant, rollout
from mjxbal.robots.hoap2 import demos
from mjxbal.robots.hoap2.settings import Hoap2StudySettings
from mjxbal.runner import readings
from mjxbal.runner.pieces import Runner
from mjxbal.runner.readings import Reading

BOARD = (0.185, -0.13, 0.33, 0.0)   # the board's face, 7 mm ahead of the sponge in the stance
# the taught board, and the same board moved 5 cm along its face (toward the body's
# middle) and turned 15 degrees about the vertical, either way
BOARDS = {"taught": BOARD,
          "moved 5 cm, turned +15 deg": (0.185, -0.08, 0.33, float(np.radians(15.0))),
          "moved 5 cm, turned -15 deg": (0.185, -0.08, 0.33, float(np.radians(-15.0)))}
TOUCH_MARKS = ((0.0, 0.0), (0.05, 0.0), (0.0, 0.05))  # (u, v) on the face, m: origin first
TOUCH_HOLD_S = 1.5                  # the hand is held on each mark this long ...
TOUCH_READ_S = 1.2                  # ... and its position read this far into the hold
TOUCH_PRESS = 10.0                  # N the teacher presses each touch with
SETTLE_S = 0.5                      # recorded after the longest demonstration ends

FAITHFUL = Reading("faithful", {}, "Fig. 7 as the text gives it: a feedback loop driving the "
                   "feet's force estimate to the reference (P + I), the ankle regulator "
                   "leaving the static force to the lean, the lean bounded inside the "
                   "support polygon (CoM 1 cm inside the toes, ZMP 1 cm inside heel and toe)")
OTHER_READINGS = (
    *(Reading(f"ZMP margin {cm:g} cm", {"zmp_margin": cm / 100.0}, "between the two: how "
              "each goal moves with the margin (no margin is chosen from these rows)")
      for cm in (1.25, 1.5, 1.75)),
    Reading("ZMP margin 2 cm", {"zmp_margin": 0.02}, "the margin is the paper's open "
            "choice: 2 cm instead of 1 cm (less force carried, more room to sway)"),
    Reading("leaning onto the board", {"com_limit": 1.0}, "Fig. 1(d-e) read as leaning on "
            "the board: only the ZMP bounded, the CoM may pass the toes"),
    Reading("no force feedback", {"force_kp": 0.0, "force_ki": 0.0}, "the arm presses the "
            "reference open loop; the feet's estimate only reported"),
    Reading("ZMP recentring loop", {"force_kp": 0.0, "force_ki": 0.0, "zmp_feedback": 1.0},
            "the loop built before: the press corrected toward the ZMP at the soles' middle"),
    Reading("ankles carry the weight", {"carry": 0.0}, "the regulator built before: the "
            "ankles carry the weight's whole moment, so the lean makes no push"),
    Reading("as built before", {"force_kp": 0.0, "force_ki": 0.0, "zmp_feedback": 1.0,
                                "carry": 0.0, "com_limit": 1.0},
            "the earlier loop, regulator and unbounded lean together (on today's arm and "
            "soles)"),
    Reading("human speed", {"demo_speed": 0.4}, "the demonstrations at the paper's 0.4 m/s "
            "peak hand speed (Fig. 10), the faithful controller"),
    Reading("ankle rolls carry the lateral moment", {"split_roll": False}, "the lower body "
            "as built before: each ankle's roll takes half the lateral moment whatever its "
            "foot's load, so the feet roll onto their edges (teaching, reproduction and "
            "touches alike)"),
    Reading("taught under the joint-space hip rule", {"teach_hip": 1}, "the demonstration "
            "phase's balance as built before: ankle + hip by the joint-space rule instead "
            "of Reaction Null Space, while touched and taught"),
)
TRACED = frozenset({"force_kp", "force_ki", "zmp_feedback", "carry", "com_limit",
                    "zmp_margin", "demo_speed"})


def episodes(runner: Runner, name: str, env: Hoap2Env, tasks: Hoap2Task, hips: np.ndarray,
             chunk: int, devices: int) -> Any:
    """One `env.max_steps` episode per task, the balance chosen by its row of `hips` (the
    env's action: 0 ankle strategy alone, 1 ankle + hip by the joint-space rule, 2 by
    Reaction Null Space), with per-step observations
    (numpy)."""
    def block(shared, task, hip):
        del shared
        run = lambda t, h: rollout(env, constant(h), jax.random.PRNGKey(0), t,  # noqa: E731
                                   env.max_steps, keep_steps=True)
        return sharded_vmap(run, chunk, devices)(task, hip)

    rows = (tasks, jnp.asarray(hips, jnp.int32))
    return runner.blocks(name, f"{name} block", block, jnp.zeros(()), rows,
                         max(chunk, 1) * 4, env.max_steps)


def resample(obs: np.ndarray, dt: float, duration: float, samples: int
             ) -> tuple[np.ndarray, np.ndarray]:
    """Times (samples,) over [0, duration] and the observations (samples, obs) there
    (obs[k] is the state after k control steps)."""
    t = np.linspace(0.0, duration, samples)
    steps = np.arange(obs.shape[0]) * dt
    return t, np.stack([np.interp(t, steps, obs[:, j]) for j in range(obs.shape[1])], 1)


def study_readings(s: Hoap2StudySettings) -> tuple[Reading, ...]:
    """The readings `s.parts` asks for, the faithful first."""
    return (((FAITHFUL,) if "teaching" in s.parts else ())
            + (OTHER_READINGS if "readings" in s.parts else ()))


def balance(s: Hoap2StudySettings) -> BalanceGains:
    """The lower body's balance gains a study setting asks for."""
    return BalanceGains(split_roll=s.split_roll)


def force_control(s: Hoap2StudySettings) -> ForceControl:
    return ForceControl.make(kp=s.force_kp, ki=s.force_ki, zmp_feedback=s.zmp_feedback,
                             carry=s.carry, com_limit=s.com_limit, zmp_margin=s.zmp_margin)


def _board_tasks(paths, forces, durations, boards, estimates, controls) -> Hoap2Task:
    """A batch of board tasks, one per row of every argument (numpy)."""
    return stack_trees([Hoap2Task.make(board=b, path=p, force=f, duration=d, estimate=e,
                                  control=c)
                   for p, f, d, b, e, c in zip(paths, forces, durations, boards, estimates,
                                               controls, strict=True)])


def touch_path() -> tuple[np.ndarray, np.ndarray, float]:
    """The teacher's path over the three marks (a raised-cosine move onto each, then
    held), its press, and its duration."""
    duration = TOUCH_HOLD_S * len(TOUCH_MARKS)
    t = np.linspace(0.0, duration, demos.SAMPLES)
    k = np.minimum((t // TOUCH_HOLD_S).astype(int), len(TOUCH_MARKS) - 1)
    marks = np.array(TOUCH_MARKS)
    before = marks[np.maximum(k - 1, 0)]
    a = np.clip((t - k * TOUCH_HOLD_S) / 0.5, 0.0, 1.0)
    a = np.where(k == 0, 1.0, 0.5 - 0.5 * np.cos(np.pi * a))
    uv = before + a[:, None] * (marks[k] - before)
    press = TOUCH_PRESS * np.clip(t / 0.3, 0.0, 1.0)
    return np.concatenate([uv, np.zeros((t.size, 1))], 1), press, duration


def touch(s: Hoap2StudySettings, runner: Runner) -> dict[str, Any]:
    """Each board's pose estimated from three touches of the sponge."""
    path, press, duration = touch_path()
    env = envs.make("hoap2_teach", episode_time=duration, balance=balance(s))
    n = len(BOARDS)
    tasks = _board_tasks([path] * n, [press] * n, [duration] * n, list(BOARDS.values()),
                         [BOARD] * n, [ForceControl.make()] * n)
    runner.log(f"touching {n} boards at {len(TOUCH_MARKS)} marks each")
    trace = episodes(runner, "touch", env, tasks, np.full(n, s.teach_hip), s.chunk,
                     s.devices)
    steps = [int(round((i * TOUCH_HOLD_S + TOUCH_READ_S) / env.dt)) for i in range(3)]
    local = trace.obs[:, steps, :3]      # in the reference frame BOARD
    to_world = jax.vmap(lambda x: hoap2_arm.from_board(x, jnp.asarray(BOARD, jnp.float32)))
    points = np.stack([np.asarray(to_world(jnp.asarray(p))) for p in local])
    estimates = np.stack([np.asarray(hoap2_arm.board_from_touches(jnp.asarray(p)))
                          for p in points])
    return {"names": list(BOARDS), "true": np.array(list(BOARDS.values())),
            "points": points, "estimate": estimates, "failed": trace.failed}


def teach(s: Hoap2StudySettings, runner: Runner, speeds: list[float],
          estimate: np.ndarray) -> dict[str, Any]:
    """The four demonstrations at each of `speeds` (m/s peak; 0 as scripted), simulated
    on the taught board and recorded in its estimated frame; rows speed-major."""
    intended = [demos.path(n, demos.pace_for(n, v) if v > 0 else 1.0)
                for v in speeds for n in demos.NAMES]
    durations = np.array([d for _, _, d in intended])
    env = envs.make("hoap2_teach", episode_time=durations.max() + SETTLE_S, balance=balance(s))
    n = len(intended)
    tasks = _board_tasks([p for p, _, _ in intended], [f for _, f, _ in intended], durations,
                         [BOARD] * n, [estimate] * n, [ForceControl.make()] * n)
    runner.log(f"teaching: {n} demonstrations ({env.max_steps} steps each)")
    trace = episodes(runner, "teach", env, tasks, np.full(n, s.teach_hip), s.chunk,
                     s.devices)
    # a demonstration during which the robot fell is kept up to just before the fall
    fell_at = np.where(trace.failed > 0, trace.end_step * env.dt, np.inf)
    kept = np.minimum(durations, fell_at - SETTLE_S)
    records = [resample(trace.obs[i], env.dt, kept[i], s.samples) for i in range(n)]
    return {"names": list(demos.NAMES) * len(speeds), "speeds": np.repeat(speeds, 4),
            "durations": kept, "scripted_durations": durations, "fell_at": fell_at,
            "intended": np.stack([p for p, _, _ in intended]),
            "intended_force": np.stack([f for _, f, _ in intended]),
            "t": np.stack([r[0] for r in records]), "record": np.stack([r[1] for r in records]),
            "failed": trace.failed, "peak_hip_weight": trace.metrics["peak_hip_weight"],
            "peak_weight_off_feet": trace.metrics["peak_weight_off_feet"],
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


def reproduce(s: Hoap2StudySettings, runner: Runner, rows: list[tuple[int, int, ForceControl]],
              taught: dict[str, Any], learned: dict[str, Any], touched: dict[str, Any]
              ) -> dict[str, Any]:
    """Each (demonstration row, board, controller) of `rows` reproduced on the robot by
    hybrid position/force control, on the board's estimate."""
    durations = taught["durations"]
    env = envs.make("hoap2_reproduce", episode_time=durations.max() + SETTLE_S,
                    balance=balance(s))
    demo, board = [r[0] for r in rows], [r[1] for r in rows]
    tasks = _board_tasks(learned["position"][demo], learned["force"][demo], durations[demo],
                         touched["true"][board], touched["estimate"][board],
                         [r[2] for r in rows])
    runner.log(f"reproduction: {len(rows)} trajectories")
    trace = episodes(runner, "reproduce", env, tasks, np.zeros(len(rows)), s.chunk, s.devices)
    return {"obs": trace.obs, "end_step": trace.end_step, "failed": trace.failed,
            "control_dt": env.dt}


def _pick(tree: dict[str, Any], rows: list[int]) -> dict[str, Any]:
    """The given rows of every per-row array of a phase's result."""
    n = len(tree["durations"]) if "durations" in tree else None
    out = {}
    for k, v in tree.items():
        if isinstance(v, np.ndarray) and v.ndim and (n is None or v.shape[0] == n):
            out[k] = v[rows]
        elif isinstance(v, list) and n is not None and len(v) == n:
            out[k] = [v[i] for i in rows]
        else:
            out[k] = v
    return out


def teaching_readings(s: Hoap2StudySettings, runner: Runner) -> dict[str, Any]:
    """Each reading's touches, teaching, learning and reproduction on every board."""

    def run_group(first: Hoap2StudySettings, group: list[Reading], runner: Runner) -> list:
        chosen = [readings.settings_for(s, r) for r in group]
        speeds = sorted({c.demo_speed for c in chosen})
        touched = touch(first, runner)
        taught = teach(first, runner, speeds, touched["estimate"][0])
        learned = learn(first, taught)
        rows = [(speeds.index(c.demo_speed) * 4 + d, b, force_control(c))
                for c in chosen for b in range(len(BOARDS)) for d in range(4)]
        done = reproduce(first, runner, rows, taught, learned, touched)
        out, per = [], len(BOARDS) * 4
        for g, c in enumerate(chosen):
            demo = [speeds.index(c.demo_speed) * 4 + d for d in range(4)]
            boards = {}
            for b, name in enumerate(BOARDS):
                mine = list(range(g * per + b * 4, g * per + b * 4 + 4))
                boards[name] = {k: (v[mine] if isinstance(v, np.ndarray) else v)
                                for k, v in done.items()}
            out.append({"touch": touched, "teaching": _pick(taught, demo),
                        "learning": {k: v[demo] for k, v in learned.items()},
                        "boards": boards})
        return out

    return readings.run(study_readings(s), s, runner, run_group, TRACED)


STRATEGIES = ("ankle", "ankle_hip", "ankle_rns")   # the env's actions 0, 1, 2


def pulls(s: Hoap2StudySettings, runner: Runner) -> dict[str, Any]:
    """A growing pull on the hand per direction, the ankle strategy alone, with the
    joint-space hip rule, and with the Reaction Null Space hip strategy."""
    env = envs.make("hoap2", episode_time=s.max_pull_time, balance=balance(s))
    k = len(STRATEGIES)
    angle = np.repeat(np.arange(s.directions) * 2 * np.pi / s.directions, k)
    hip = np.tile(np.arange(k, dtype=float), s.directions)
    rate = s.pull_rate * np.stack([np.cos(angle), np.sin(angle), np.zeros_like(angle)], 1)
    tasks = jax.vmap(lambda p: Hoap2Task.make(pull=p))(jnp.asarray(rate, jnp.float32))
    runner.log(f"pulls: {s.directions} directions, {', '.join(STRATEGIES)}")
    trace = episodes(runner, "pull", env, tasks, hip, s.chunk, s.devices)
    held = trace.end_step * env.dt * s.pull_rate
    out = {"direction_deg": np.degrees(angle[::k]), "limit": s.pull_rate * s.max_pull_time,
           "strategies": list(STRATEGIES)}
    for i, name in enumerate(STRATEGIES):
        out[name] = held[i::k]
        out[f"{name}_fell"] = trace.failed[i::k]
        out[f"{name}_peak_hip_weight"] = trace.metrics["peak_hip_weight"][i::k]
    return out


def run(s: Hoap2StudySettings, runner: Runner) -> dict[str, Any]:
    """Everything the figures and the JSON report need (numpy)."""
    out: dict[str, Any] = {"settings": dataclasses.asdict(s), "board": list(BOARD),
                           "readings": study_readings(s)}
    if out["readings"]:
        out["teaching_readings"] = teaching_readings(s, runner)
    if "pulls" in s.parts:
        out["pulls"] = pulls(s, runner)
    return out
