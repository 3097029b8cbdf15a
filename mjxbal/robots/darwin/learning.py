"""The `darwin` learning phases (paper section V-A, V-B), shared by the study and the
sweep: Q-learning the upright posture with the feet welded and only the hips moving,
from random inclinations, trial after trial; then the tables carried over to the
ankles for a few more trials. Every learner (seed) has its own table, and all of them
run as one vmapped program in checkpointed segments.

The paper's state is the body pitch in 61 cells (30 forward, 30 back, 1 upright); its
two actions are the env's 1 (+1 degree) and 2 (-1 degree). gamma is not in the paper:
0.9 here (the agent's default)."""
from __future__ import annotations

import dataclasses
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from mjxbal import envs
from mjxbal.agents import qlearning
from mjxbal.agents.discretise import Discretiser
from mjxbal.agents.qlearning import QLearningConfig
from mjxbal.batching import sharded_vmap
from mjxbal.envs.contract import Env
from mjxbal.envs.darwin.env import DarwinTask
from mjxbal.envs.darwin.gait import GaitParams
from mjxbal.envs.darwin.model import DarwinModel, stance_angles
from mjxbal.loops import trials
from mjxbal.loops.rollout import Policy, constant, either
from mjxbal.runner.pieces import Runner

NUM_STATES = 61
UPRIGHT = 30                 # the middle cell: |pitch| < 0.5 degree
CELL = np.deg2rad(1.0)       # one cell per degree of pitch, as one action moves it
ACTIONS = (1, 2)             # the paper's two: increment, decrement pitchOffset
START_DEGREES = 20           # trials start U{+-1 .. +-20} degrees from upright
CONFIG = QLearningConfig(alpha=0.2, gamma=0.9, epsilon=0.1)


def discretiser() -> Discretiser:
    """61 one-degree cells of the body pitch (obs[0]), the ends catching the rest."""
    half = (NUM_STATES / 2) * CELL
    return Discretiser.make([-half], [half], NUM_STATES, features=(0,))


def learning_env(joint: str, max_trial_steps: int) -> Any:
    """Feet welded, the offset on `joint` ("hip" or "ankle"), a trial ending upright."""
    return envs.make("darwin", welded=True, offset_joint=joint, end_at_goal=True,
                     max_steps=max_trial_steps)


def random_inclination(key: jax.Array) -> DarwinTask:
    """A trial's start: standing still (gait stance, no feedback), turned by a whole
    number of degrees in +-1 .. +-20 (the offset's range) from upright."""
    k_size, k_sign = jax.random.split(key)
    size = jax.random.randint(k_size, (), 1, START_DEGREES + 1)
    sign = jnp.where(jax.random.bernoulli(k_sign), 1.0, -1.0)
    return DarwinTask.make(gait=GaitParams(scale=0.0),
                           start_offset=sign * size.astype(jnp.float32) * CELL)


def optimal_steps() -> float:
    """Mean fewest steps to upright over the trial starts: one step per degree."""
    return float(np.mean(np.arange(1, START_DEGREES + 1)))


def stance_ankle() -> float:
    """The ankles' pitch in the gait's stance (rad), the zero of the offset's effect."""
    return float(DarwinModel.ankle_pitch_of(stance_angles()))


def goal(state: Any) -> jax.Array:
    return state.metrics["goal"] > 0


def _phase(runner: Runner, name: str, env: Env, carry: Any, num_trials: int,
           max_trial_steps: int, segment: int, chunk: int, devices: int) -> Any:
    """Run every learner's trials of one phase in checkpointed segments."""
    disc = discretiser()
    seg = sharded_vmap(lambda c: trials.trials_segment(
        env, disc, CONFIG, c, segment, random_inclination, goal, max_trial_steps, ACTIONS),
        chunk, devices)
    budget = -(-num_trials * max_trial_steps // segment)
    rows = int(np.asarray(carry.trial).shape[0])

    def note(c):
        done = np.asarray(c.trial)
        return f"trials done {done.min()}-{done.max()} of {num_trials}"

    return runner.sequence(name, f"{name} segment", lambda c, i: seg(c), carry, budget,
                           segment * rows, finished=lambda c: bool(
                               (np.asarray(c.trial) >= num_trials).all()), note=note)


@dataclasses.dataclass
class Learned:
    """Both learning phases of `seeds` learners: the final tables (seeds, 61, 2), per
    phase the steps of every trial (seeds, trials) and whether it ended upright (the
    ankle phase's None without a transfer), the visits per state and the physics steps
    the trials took."""

    tables: np.ndarray
    hip_lengths: np.ndarray
    hip_reached: np.ndarray
    visits: np.ndarray
    physics_steps: int
    ankle_lengths: np.ndarray | None = None
    ankle_reached: np.ndarray | None = None


def learn(runner: Runner, key: jax.Array, seeds: int, num_trials: int,
          transfer_trials: int, max_trial_steps: int, segment: int, chunk: int,
          devices: int) -> Learned:
    """Both phases for `seeds` learners (see `Learned`)."""
    k_q, k_hip, k_ankle = jax.random.split(key, 3)
    q0 = jax.vmap(lambda k: qlearning.init_uniform(k, NUM_STATES, len(ACTIONS)))(
        jax.random.split(k_q, seeds))
    hip_env = learning_env("hip", max_trial_steps)
    # built sharded like the segments, so that the carry keeps one layout throughout
    start = jax.jit(sharded_vmap(lambda q, k: trials.trials_start(
        hip_env, q, k, random_inclination, num_trials), chunk, devices))
    runner.log(f"learning upright: {seeds} learners x {num_trials} trials, feet welded, hips")
    hips = _phase(runner, "hips", hip_env, start(q0, jax.random.split(k_hip, seeds)),
                  num_trials, max_trial_steps, segment, chunk, devices)
    out = Learned(tables=np.asarray(hips.q), hip_lengths=np.asarray(hips.lengths),
                  hip_reached=np.asarray(hips.reached), visits=np.asarray(hips.visits),
                  physics_steps=int(np.asarray(hips.lengths).sum()) * hip_env.n_substeps)
    if transfer_trials:
        ankle_env = learning_env("ankle", max_trial_steps)
        start = jax.jit(sharded_vmap(lambda q, k: trials.trials_start(
            ankle_env, q, k, random_inclination, transfer_trials), chunk, devices))
        runner.log(f"transfer to the ankles: {transfer_trials} more trials each")
        ankles = _phase(runner, "ankles", ankle_env,
                        start(hips.q, jax.random.split(k_ankle, seeds)), transfer_trials,
                        max_trial_steps, segment, chunk, devices)
        out = dataclasses.replace(
            out, tables=np.asarray(ankles.q), ankle_lengths=np.asarray(ankles.lengths),
            ankle_reached=np.asarray(ankles.reached),
            visits=out.visits + np.asarray(ankles.visits),
            physics_steps=out.physics_steps
            + int(np.asarray(ankles.lengths).sum()) * ankle_env.n_substeps)
    return out


def correction(q: jax.Array, use_rl: jax.Array) -> Policy:
    """Gait + RL correction (the table's greedy action, held while upright) where the
    traced `use_rl` holds, else the gait alone (action 0): one compiled program."""
    return either(use_rl, trials.deployed_policy(q, discretiser(), (UPRIGHT,), ACTIONS),
                  constant(0))


def inner_states() -> np.ndarray:
    """(61,) True for the cells strictly inside the offset's reach (+-17 degrees): at
    and near the +-20 degree limit one of the two actions does nothing, and the trials'
    starts there read a degree or so off while the body settles."""
    return np.abs(np.arange(NUM_STATES) - UPRIGHT) <= START_DEGREES - 3


def toward_upright(q: np.ndarray) -> np.ndarray:
    """Per table (seeds, 61, 2) and state: does the greedy action turn the body toward
    upright (decrement when forward, increment when back)? True in the upright cell,
    where the deployed policy holds."""
    greedy = np.asarray(q).argmax(-1)           # column 0 = +1 degree, 1 = -1 degree
    cells = np.arange(NUM_STATES)
    want = np.where(cells > UPRIGHT, 1, 0)       # forward: decrement; back: increment
    return (greedy == want[None, :]) | (cells == UPRIGHT)[None, :]


def points_upright(q: np.ndarray, visited: np.ndarray) -> np.ndarray:
    """Per table: does it turn the body toward upright in every `visited` state?"""
    return (toward_upright(q) | ~visited).all(axis=1)


def pointing_share(q: np.ndarray, visited: np.ndarray) -> float:
    """Share of (table, visited state off upright) pairs turning the body toward upright."""
    mask = visited & (np.arange(NUM_STATES) != UPRIGHT)[None, :]
    return float((toward_upright(q) & mask).sum() / max(mask.sum(), 1))


def wrong_states(q: np.ndarray, visited: np.ndarray) -> dict[int, int]:
    """How many tables turn the body away from upright in each visited state (degrees)."""
    wrong = (visited & ~toward_upright(q)).sum(0)
    return {int(c - UPRIGHT): int(n) for c, n in enumerate(wrong) if n}
