"""The `arm` study. Hammering: Monte Carlo control learning to strike the nail inside a
velocity window, many seeds for each of the paper's two windows, under the reading of
the paper the page names faithful and, beside it, every other reading of its ambiguous
sentences (`READINGS`: when the agent decides, when epsilon meets its random value, how
the energy term is added, what the window is on, the control period); readings that
differ only in traced choices share one vmapped program, trained in checkpointed
segments. Then a greedy strike of one learned run per window (the paper's Figure 7).
Whiteboard: see `whiteboard`."""
from __future__ import annotations

import dataclasses
from typing import Any

import jax
import numpy as np

from mjxbal import envs
from mjxbal.agents import Discretiser
from mjxbal.agents.montecarlo import MCConfig
from mjxbal.batching import stack_trees
from mjxbal.envs.arm.hammer import WINDOW_ON, HammerTask
from mjxbal.loops import mc
from mjxbal.loops.qlearning import greedy_policy
from mjxbal.loops.rollout import rollout
from mjxbal.robots.arm import whiteboard
from mjxbal.robots.arm.settings import ArmStudySettings
from mjxbal.runner import readings
from mjxbal.runner.pieces import Runner
from mjxbal.runner.readings import Reading

WINDOWS = {"[-4.25, -3.75]": (-4.25, -3.75), "[-3.75, -3.25]": (-3.75, -3.25)}
PAPER_EPISODES = {"[-4.25, -3.75]": 110, "[-3.75, -3.25]": 600}
PAPER_STEP_CAP_S = 3000 * 0.003  # the paper's 3000 steps, at the only period it gives
FAITHFUL = Reading(
    "faithful", {},
    "a decision each time the 12-bin state changes (the paper adds energy 'each time the "
    "state changes'), checked every 3 ms (the only period the paper gives); epsilon of eq. 5 "
    "per episode, 'compared with a random value' at each selection; eq. 2 summed per state "
    "change, no dt; the window on the end effector's z velocity in m/s (named twice)")
OTHER_READINGS = (
    Reading("decide every 3 ms", {"decide": "control step"},
            "an action every command period, held for none (the project's reading before)"),
    Reading("decide every 10 ms", {"decide": "control step", "control_ms": 10.0},
            "the paper gives no control period for hammering"),
    Reading("decide every 30 ms", {"decide": "control step", "control_ms": 30.0},
            "the whiteboard's re-planning period"),
    Reading("epsilon once per episode", {"epsilon_draw": "episode"},
            "eq. 5 is per episode: one random value per episode, the whole episode random "
            "or greedy"),
    Reading("energy integrated (J)", {"energy": "integrated"},
            "eq. 2's power times dt: the work, about 100x smaller"),
    Reading("window on the shoulder motor (rad/s)", {"window_on": WINDOW_ON[1]},
            "the unit the paper writes; the joint's sign is not given"),
    Reading("window on the elbow motor (rad/s)", {"window_on": WINDOW_ON[2]},
            "the belt-driven motor 2, the one that adjusts the speed before arrival (Fig. 7)"),
    Reading("as built before (3 ms steps, integrated)",
            {"decide": "control step", "energy": "integrated"},
            "the project's implementation before this reading of the paper"),
)
READINGS = (FAITHFUL,) + OTHER_READINGS
TRACED = frozenset({"decide", "epsilon_draw", "energy", "window_on"})


def study_readings(s: ArmStudySettings) -> tuple[Reading, ...]:
    """The readings `s.parts` asks for, the faithful first."""
    return (((FAITHFUL,) if "hammer" in s.parts else ())
            + (OTHER_READINGS if "readings" in s.parts else ()))


def make_env(s: ArmStudySettings) -> Any:
    """The hammering env at the reading's control period (the step cap kept at 9 s)."""
    dt = s.control_ms / 1000.0
    return envs.make("arm", torque=s.torque, control_dt=dt,
                     max_steps=int(round(PAPER_STEP_CAP_S / dt)))


def mc_config(s: ArmStudySettings) -> MCConfig:
    """The learner's reading: when it decides and when epsilon meets its random value."""
    return MCConfig(decide_on_change=float(s.decide == "state change"),
                    epsilon_per_episode=float(s.epsilon_draw == "episode"))


def task_for(s: ArmStudySettings, window: str) -> HammerTask:
    """The reading's task for one window: what it is on, how energy is added."""
    low, high = WINDOWS[window]
    return HammerTask.make(low, high, WINDOW_ON.index(s.window_on),
                           float(s.energy == "per state change"))


def _rows(s: ArmStudySettings, group: list[Reading]) -> list[tuple[str, str, ArmStudySettings]]:
    """(reading, window, its settings) of every run of a group, reading- then window-major."""
    out = []
    for r in group:
        each = readings.settings_for(s, r)
        seeds = s.seeds if r is FAITHFUL else s.reading_seeds
        out += [(r.name, w, each) for w in WINDOWS for _ in range(seeds)]
    return out


def train(s: ArmStudySettings, first: ArmStudySettings, rows: list[tuple], runner: Runner
          ) -> tuple[Any, Any, Discretiser, HammerTask]:
    """Every run of a group trained until learned or out of budget."""
    env = make_env(first)
    disc = Discretiser.make(env.config.obs_low, env.config.obs_high, env.config.bins)
    tasks = stack_trees([task_for(e, w) for _, w, e in rows])
    configs = stack_trees([mc_config(e) for _, _, e in rows])
    n = len(rows)
    carry = jax.jit(mc.group_start(env, disc, s.episodes, n, s.devices))(
        jax.random.split(jax.random.PRNGKey(s.seed), n), tasks)
    seg = mc.group_segment(env, disc, s.segment, s.episodes, "in_window", n, s.devices,
                           streak=s.streak)
    steps = int(round(s.train_steps * 3.0 / first.control_ms))  # the same time budget

    def note(c: Any) -> str:
        learned = np.asarray(c.learned_at) >= 0
        return (f"episodes {np.asarray(c.episodes_done).min()}-"
                f"{np.asarray(c.episodes_done).max()}, learned {learned.sum()}/{n}")

    runner.log(f"hammering: {n} Monte Carlo runs at {first.control_ms:g} ms")
    carry = runner.sequence("hammer", "hammer segment", lambda c, i: seg(c, tasks, configs),
                            carry, -(-steps // s.segment), s.segment * n,
                            finished=lambda c: mc.group_finished(c, s.episodes), note=note)
    return env, carry, disc, tasks


def strikes(env: Any, disc: Discretiser, tasks: HammerTask, carry: Any, picks: dict[str, np.ndarray]
            ) -> dict[str, Any]:
    """A greedy strike (per-step trace) of each window's first learned run among `picks`
    (row indices per window), or, where none learned, of the run that ended on the
    longest streak of strikes in the window."""
    learned, streak = np.asarray(carry.learned_at), np.asarray(carry.streak)
    strike = jax.jit(lambda q, t: rollout(env, greedy_policy(q, disc), jax.random.PRNGKey(0),
                                          t, env.max_steps, keep_steps=True))
    out = {}
    for name, rows in picks.items():
        done = rows[learned[rows] >= 0]
        i = int(done[0]) if done.size else int(rows[np.argmax(streak[rows])])
        trace = strike(carry.q[i], jax.tree.map(lambda x, i=i: x[i], tasks))
        out[name] = {"row": i, "learned": bool(learned[i] >= 0), "trace": jax.device_get(trace),
                     "torques": np.asarray(jax.vmap(env.motor_torques)(trace.actions))}
    return out


def _slice(carry: Any, rows: np.ndarray) -> dict[str, Any]:
    """One reading's runs of a trained group, as numpy."""
    take = lambda x: np.asarray(x)[rows]  # noqa: E731
    return {"learned_at": take(carry.learned_at), "episodes_done": take(carry.episodes_done),
            "dropped_visits": take(carry.dropped),
            "episodes": jax.tree.map(take, jax.device_get(carry.episodes))}


def hammer_readings(s: ArmStudySettings, runner: Runner) -> dict[str, dict[str, Any]]:
    """Each reading's runs: windows, learned-at, episodes and (faithful) the strikes."""

    def run_group(first: ArmStudySettings, group: list[Reading], runner: Runner) -> list:
        rows = _rows(s, group)
        env, carry, disc, tasks = train(s, first, rows, runner)
        out = []
        for r in group:
            mine = np.array([i for i, row in enumerate(rows) if row[0] == r.name])
            result = {"windows": [rows[i][1] for i in mine], "control_dt": env.dt,
                      **_slice(carry, mine)}
            if r is FAITHFUL:
                picks = {w: mine[[rows[i][1] == w for i in mine]] for w in WINDOWS}
                result["strikes"] = strikes(env, disc, tasks, carry, picks)
            out.append(result)
        return out

    return readings.run(study_readings(s), s, runner, run_group, TRACED)


def run(s: ArmStudySettings, runner: Runner) -> dict[str, Any]:
    """Everything the figures and the JSON report need (numpy)."""
    out: dict[str, Any] = {"settings": dataclasses.asdict(s), "readings": study_readings(s)}
    if out["readings"]:
        out["hammer"] = hammer_readings(s, runner)
    if "whiteboard" in s.parts:
        out["whiteboard"] = whiteboard.run(s, runner)
    return out
