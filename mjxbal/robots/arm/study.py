"""The `arm` study. Hammering: Monte Carlo control learning to strike the nail inside a
velocity window, many seeds for each of the paper's two windows, all runs one sharded,
vmapped program trained in checkpointed segments; then a greedy strike of one learned
run per window (the paper's Figure 7). Whiteboard: see `whiteboard`."""
from __future__ import annotations

import dataclasses
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from mjxbal import envs
from mjxbal.agents import Discretiser
from mjxbal.agents.montecarlo import MCConfig
from mjxbal.envs.arm.hammer import HammerTask
from mjxbal.loops import mc
from mjxbal.loops.qlearning import greedy_policy
from mjxbal.loops.rollout import rollout
from mjxbal.robots.arm import whiteboard
from mjxbal.robots.arm.settings import ArmStudySettings
from mjxbal.runner.pieces import Runner

WINDOWS = {"[-4.25, -3.75]": (-4.25, -3.75), "[-3.75, -3.25]": (-3.75, -3.25)}
PAPER_EPISODES = {"[-4.25, -3.75]": 110, "[-3.75, -3.25]": 600}
BINS = 12  # the paper's bins per state variable


def hammer_setup(s: ArmStudySettings) -> tuple[Any, Discretiser, HammerTask, list[str]]:
    """The env, the paper's 12-bin grid, and one task per run (window-major)."""
    env = envs.make("arm", torque=s.torque)
    disc = Discretiser.make(env.config.obs_low, env.config.obs_high, BINS)
    names = [n for n in WINDOWS for _ in range(s.seeds)]
    low, high = (jnp.asarray([WINDOWS[n][i] for n in names], jnp.float32) for i in (0, 1))
    return env, disc, jax.vmap(HammerTask.make)(low, high), names


def train(s: ArmStudySettings, runner: Runner, setup: tuple[Any, ...]) -> Any:
    """Every run of both windows (`hammer_setup`) trained until learned or out of budget."""
    env, disc, tasks, names = setup
    rows = len(names)
    carry = jax.jit(mc.group_start(env, disc, s.episodes, rows, s.devices))(
        jax.random.split(jax.random.PRNGKey(s.seed), rows), tasks)
    seg = mc.group_segment(env, disc, MCConfig(), s.segment, s.episodes, "in_window", rows,
                           s.devices, streak=s.streak)

    def note(c):
        learned = np.asarray(c.learned_at) >= 0
        return (f"episodes {np.asarray(c.episodes_done).min()}-"
                f"{np.asarray(c.episodes_done).max()}, learned {learned.sum()}/{rows}")

    runner.log(f"hammering: {rows} Monte Carlo runs ({s.seeds} per window)")
    carry = runner.sequence("hammer", "hammer segment", lambda c, i: seg(c, tasks), carry,
                            -(-s.train_steps // s.segment), s.segment * rows,
                            finished=lambda c: mc.group_finished(c, s.episodes), note=note)
    return carry


def strikes(setup: tuple[Any, ...], carry: Any) -> dict[str, Any]:
    """A greedy strike (per-step trace) of each window's first learned run, or, where
    none learned, of the run that ended on the longest streak of strikes in the window."""
    env, disc, tasks, names = setup
    learned, streak = np.asarray(carry.learned_at), np.asarray(carry.streak)
    strike = jax.jit(lambda q, t: rollout(env, greedy_policy(q, disc), jax.random.PRNGKey(0),
                                          t, env.max_steps, keep_steps=True))
    out = {}
    for name in WINDOWS:
        rows = np.array([i for i, n in enumerate(names) if n == name])
        done = rows[learned[rows] >= 0]
        i = int(done[0]) if done.size else int(rows[np.argmax(streak[rows])])
        task = jax.tree.map(lambda x, i=i: x[i], tasks)
        trace = strike(carry.q[i], task)
        out[name] = {"row": i, "learned": bool(learned[i] >= 0), "trace": jax.device_get(trace),
                     "torques": np.asarray(jax.vmap(env.motor_torques)(trace.actions))}
    return out


def run(s: ArmStudySettings, runner: Runner) -> dict[str, Any]:
    """Everything the figures and the JSON report need (numpy)."""
    out: dict[str, Any] = {"settings": dataclasses.asdict(s)}
    if "hammer" in s.parts:
        setup = hammer_setup(s)
        carry = train(s, runner, setup)
        env, _, _, names = setup
        out["hammer"] = {"windows": names, "control_dt": env.dt,
                         "learned_at": np.asarray(carry.learned_at),
                         "episodes_done": np.asarray(carry.episodes_done),
                         "dropped_visits": np.asarray(carry.dropped),
                         "episodes": jax.device_get(carry.episodes),
                         "strikes": strikes(setup, carry)}
    if "whiteboard" in s.parts:
        out["whiteboard"] = whiteboard.run(s, runner)
    return out
