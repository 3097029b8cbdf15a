"""The `ars` sweep: the lower-body controller alone (arms held) against the arm rotation
strategy learned by tabular Q-learning, over the grid of push directions and impulses.

Two training protocols:
- `shared` (default): `--seeds` independent learners, each a mirror-symmetric Q-table
  (`agents.mirror_q`: a state and its mirror image share one row, so the learned
  controller cannot tell left from right) learned by `--envs` envs in parallel over
  random pushes (direction uniform on the circle, impulse uniform on [0, max]), all in
  one program; then each learner's table is deployed under SPIBB (`--spibb`: only
  actions tried that often in a state, else the arms held) on the whole grid. One
  controller for every push, as a robot would carry; the table reports the median
  over learners and their range.
- `per-push`: the paper's protocol, one Q-table learned per (direction, impulse) cell
  with a single env, evaluated on its own cell.
"""
from __future__ import annotations

import time
from functools import partial
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from mjxbal import envs
from mjxbal.agents import Discretiser, QLearningConfig
from mjxbal.agents.mirror_q import Mirror
from mjxbal.envs.ars.env import SOLE_GEOMS
from mjxbal.envs.capture import lip_bound
from mjxbal.envs.contract import Env
from mjxbal.envs.push import PushTask
from mjxbal.envs.push_curriculum import PushSampler
from mjxbal.loops import mirror_qlearning as mql
from mjxbal.loops import qlearning as ql
from mjxbal.loops.rollout import constant, rollout
from mjxbal.robots.ars import ppo as ars_ppo
from mjxbal.robots.ars.settings import ArsSweepSettings
from mjxbal.runner import grid
from mjxbal.runner.pieces import Runner
from mjxbal.runner.sweep import Column, LearningCurve, SweepResult

CONTROLLERS = ("baseline", "ars")
LABELS = {"baseline": "lower body only (arms held)",
          "ars": "with ARS (Q-learning; median over learners, band: their range)",
          "ppo": ars_ppo.LABEL}
LATERAL = (False, True) * 4   # the leftward features change sign in the mirror


def discretiser(env: Env, bins: int, ranges: float = 1.0) -> Discretiser:
    """A grid of `bins` cells per feature over `ranges` times the env's state scale."""
    scale = ranges * np.asarray(env.config.state_scale, np.float32)
    return Discretiser.make(-scale, scale, bins)


def mirror(env: Env, disc: Discretiser) -> Mirror:
    """The robot's left-right symmetry on the discretised state and the arm actions."""
    return Mirror.make(disc, LATERAL, tuple(int(a) for a in np.asarray(env.mirror_action)))


def _levels(carry: Any) -> str:
    """The staircase's levels, folded direction 0 -> 180 deg (learners' median)."""
    if not bool(np.asarray(carry.sampler.staircase).any()):
        return ""
    levels = np.median(np.asarray(carry.sampler.level), axis=0)
    return "levels " + " ".join(f"{x:.0f}" for x in levels)


def _fall_curve(totals: np.ndarray) -> LearningCurve:
    """Of the training episodes that ended in each segment (every learner's envs), the
    fraction that ended in a fall; `totals` is (segments, [episodes, falls]) after each."""
    ended = np.diff(totals, axis=0, prepend=0.0)
    rate = np.where(ended[:, 0] > 0, ended[:, 1] / np.maximum(ended[:, 0], 1.0), np.nan)
    return LearningCurve(x=[float(i + 1) for i in range(len(totals))],
                         x_label="training segment (one episode length)",
                         y_label="episodes ended that fell",
                         series={"fraction (all learners)": [round(float(r), 4) for r in rate]})


def mirror_pairs(directions_deg: Any) -> list[tuple[int, int]]:
    """The (i, j), i < j, of the directions that are each other's mirror image
    (theta and 360 - theta)."""
    dirs = np.round(np.asarray(directions_deg, float), 6)
    out = []
    for i, d in enumerate(dirs):
        j = np.flatnonzero(np.isclose(dirs, (360.0 - d) % 360.0))
        if j.size and j[0] > i:
            out.append((i, int(j[0])))
    return out


class ArsSweep:
    """The `ars` robot's `SweepSpec`."""

    robot = "ars"
    controllers = CONTROLLERS
    labels = LABELS
    note = "(N·s; paper: ratio 1.01-1.14)"

    def __init__(self, settings: ArsSweepSettings,
                 variants: tuple[tuple[str, str, float], ...] | None = None):
        """`variants`: (pushes, update, epsilon) rules, each given `--seeds` learners,
        all trained in one program (default: the settings' own)."""
        self.s = s = settings.resolved()
        self.variants = variants or ((s.pushes, s.update, s.epsilon),)
        self.learners = len(self.variants) * s.seeds
        self.env = envs.make("ars", control_dt=s.control_dt)
        self.mj_model = self.env.mj_model   # what a clip draws
        self.metric_names = self.env.metric_names
        self.disc = discretiser(self.env, s.bins, s.ranges)
        self.qcfg = QLearningConfig()
        # Pessimistic start: an untried arm action is taken to be as bad as an immediate
        # fall, so the learned policy leaves "arms held" only where trying did better.
        self.q_init = self.env.config.reward_fail
        self.per_push = s.policy == "per-push"
        self.mirror = mirror(self.env, self.disc)
        # a cell runs the baseline and every learner's table (per-push: one pair)
        self.authority = s.authority == "on" or "open_loop" in s.controllers
        self.ppo = "ppo" in s.controllers
        # PPO acts on the same robot with continuous arms (the swings' square, filled)
        self.ppo_env = envs.make("ars", control_dt=s.control_dt, arms="continuous") \
            if self.ppo else None
        self.controllers = CONTROLLERS + (("open_loop",) if self.authority else ()) + (
            ("ppo",) if self.ppo else ())
        self.rollouts = (2 if self.per_push else 1 + self.learners) + (
            self.env.num_actions - 1 if self.authority else 0) + int(self.ppo)
        self.chunk = max(1, s.chunk // self.rollouts) if not self.per_push else s.chunk
        self.block_cells = self.chunk * (1 if self.per_push else 4)
        self.devices = s.devices

    def _episode_steps(self) -> int:
        return self.s.episodes * self.env.max_steps

    def train(self, runner: Runner, key: jax.Array) -> tuple[Any, dict[str, Any]]:
        """shared: Q-learning in segments of one episode length, checkpointed; per-push:
        nothing yet (each cell learns its own table), only the cells' training keys."""
        s, env = self.s, self.env
        if self.per_push:
            return jax.random.split(key, s.cells), {}
        rule = lambda i, value: jnp.repeat(jnp.asarray(  # noqa: E731
            [v[i] == value for v in self.variants]), s.seeds)
        sampler = PushSampler.make(rule(0, "staircase"), s.max_impulse)
        k_init, k_loop = jax.random.split(key)
        carry = jax.jit(partial(mql.group_init, env, self.disc, sampler=sampler,
                                learners=self.learners, envs_each=s.envs, q_init=self.q_init,
                                sequential=rule(1, "sequential")))(k_init)

        epsilon = jnp.repeat(jnp.asarray([v[2] for v in self.variants], jnp.float32), s.seeds)

        def segment(both, i):
            """One episode length of training, and the totals after it (the curve)."""
            carry, totals = both
            carry = mql.group_segment(env, self.disc, self.mirror, self.qcfg, carry,
                                      jax.random.fold_in(k_loop, i), env.max_steps,
                                      chunk_size=s.chunk, devices=s.devices, epsilon=epsilon)
            st = carry.stats
            return carry, totals.at[i].set(jnp.stack([st.episodes, st.failures]))

        rules = ", ".join(f"{p} pushes + {u} updates, epsilon {e:g}" for p, u, e in self.variants)
        runner.log(f"shared Q-learning: {self.learners} learners x {s.envs} envs, "
                   f"{s.episodes} segments of {env.max_steps} steps; {rules}")
        carry, totals = runner.sequence(
            "train", "train segment", segment, (carry, jnp.zeros((s.episodes, 2), jnp.float32)),
            s.episodes, self.learners * s.envs * env.max_steps, note=lambda b: _levels(b[0]))
        stats = {"train_episodes": int(carry.stats.episodes),
                 "train_failures": int(carry.stats.failures),
                 "learning_curve": _fall_curve(np.asarray(totals))}
        runner.log(f"trained: {stats['train_episodes']} episodes, "
                   f"{stats['train_failures']} ended in a fall")
        # the baseline rides along as table 0: empty, it picks the arms held everywhere
        # (all ties go to action 0), so one vmapped rollout serves every controller
        empty = jnp.zeros_like(carry.q[:1])
        shared = (jnp.concatenate([empty, carry.q]), jnp.concatenate([empty, carry.visits]))
        if self.ppo:
            params, stats["ppo"] = self._train_ppo(runner)
            shared = shared + (params,)
        return shared, stats

    def _train_ppo(self, runner: Runner) -> tuple[Any, dict[str, Any]]:
        """brax's PPO through the adapter (`robots.ars.ppo`), checkpointed whole; its
        evaluations along the way and its wall time."""
        s = self.s
        # kept as a list of arrays (brax's normaliser state holds a float), the same
        # whether trained now or restored
        leaves, tree = jax.tree.flatten(ars_ppo.params_like(self.ppo_env))
        like = {"params": [jnp.asarray(x) for x in leaves], "wall_s": jnp.zeros(()),
                "evaluations": jnp.zeros((ars_ppo.SETTINGS["num_evals"], 3), jnp.float32)}

        def run():
            t0 = time.perf_counter()
            params, found = ars_ppo.train(self.ppo_env, s.max_impulse, s.ppo_steps, s.seed,
                                          runner.log)
            rows = jnp.asarray([[e["env_steps"], e["episode_reward"], e["fell"]] for e in found],
                               jnp.float32)
            return {"params": [jnp.asarray(x) for x in jax.tree.leaves(params)],
                    "wall_s": jnp.asarray(time.perf_counter() - t0),
                    "evaluations": like["evaluations"].at[:len(rows)].set(rows)}

        # on the host: brax leaves its parameters on one device, and the push blocks run
        # on all of them
        got = jax.device_get(runner.once("ppo", f"brax PPO, {s.ppo_steps:,} env steps", run, like))
        rows = [{"env_steps": int(n), "episode_reward": round(float(r), 2), "fell": round(float(f), 4)}
                for n, r, f in jax.device_get(got["evaluations"])]
        return jax.tree.unflatten(tree, got["params"]), {
            "env_steps_asked": s.ppo_steps, "wall_s": round(float(got["wall_s"]), 1),
            "settings": dict(ars_ppo.SETTINGS), "evaluations": rows}

    def evaluate_cell(self, shared: Any, task: PushTask, key: jax.Array,
                      index: jax.Array) -> dict[str, Any]:
        """Arms held and every learner's deployed table on one push (per-push: the
        cell's own table, learned here first)."""
        env = self.env
        if self.per_push:
            q, stats = ql.train_q(env, self.disc, self.qcfg, shared[index], lambda _: task, 1,
                                  self._episode_steps(), chunk_size=1, q_init=self.q_init,
                                  devices=1)
            both = jax.vmap(lambda use_q: rollout(env, ql.table_or_baseline(q, self.disc, use_q),
                                                  key, task, env.max_steps))(
                jnp.array([False, True]))
            pick = lambda i: jax.tree.map(lambda x: x[i], both)  # noqa: E731
            return {"baseline": pick(0), "ars": pick(1), "train_episodes": stats.episodes}
        tables, visits = shared[:2]
        runs = jax.vmap(lambda q, v: rollout(
            env, mql.greedy_policy(q, v, self.disc, self.mirror, self.s.spibb), key, task,
            env.max_steps))(tables, visits)
        pick = lambda sl: jax.tree.map(lambda x: x[sl], runs)  # noqa: E731
        out = {"baseline": pick(0), "ars": pick(slice(1, None))}
        if self.authority:   # every arm swing but "held", held from the start
            out["open_loop"] = jax.vmap(lambda a: rollout(env, constant(a), key, task,
                                                          env.max_steps))(
                jnp.arange(1, env.num_actions))
        if self.ppo:
            out["ppo"] = rollout(self.ppo_env, ars_ppo.policy(self.ppo_env, shared[2]), key,
                                 task, env.max_steps)
        return out

    def cell_env_steps(self) -> int:
        return (self.env.max_steps * self.rollouts
                + (self._episode_steps() if self.per_push else 0))

    def _train_env_steps(self) -> int:
        cells = self.s.cells if self.per_push else self.s.envs * self.learners
        return cells * self._episode_steps() + (self.s.ppo_steps if self.ppo else 0)

    def steps(self, result: SweepResult) -> tuple[int, int]:
        env_steps = (self._train_env_steps()
                     + self.rollouts * self.s.cells * self.env.max_steps)
        if self.ppo and "ppo" in result.trained:   # brax rounds the budget up to whole epochs
            env_steps += int(result.trained["ppo"]["evaluations"][-1]["env_steps"]) - self.s.ppo_steps
        return env_steps, env_steps * self.env.n_substeps

    def _seed_grids(self, result: SweepResult) -> list[np.ndarray]:
        """Each learner's survival grid (directions, impulses); one for per-push."""
        survived = result.survived("ars")
        if survived.ndim == 2:
            return [survived]
        return [survived[..., k] for k in range(survived.shape[-1])]

    def per_seed(self, result: SweepResult) -> np.ndarray:
        """The largest impulse each learner's table survived, per direction
        (directions, learners)."""
        return np.stack([grid.largest_survived(g, result.impulses)
                         for g in self._seed_grids(result)], axis=1)

    def columns(self, result: SweepResult) -> list[Column]:
        imps = result.impulses
        base = grid.largest_survived(result.survived("baseline"), imps)
        seeds = self.per_seed(result)
        ars, low, high = np.median(seeds, axis=1), seeds.min(axis=1), seeds.max(axis=1)
        bound = lip_bound(self.env.mj_model, list(SOLE_GEOMS), "trunk", result.directions_deg)
        top = imps[-1]
        ratio = lambda x: [round(float(a / b), 4) if b > 0 else None  # noqa: E731
                           for a, b in zip(x, base, strict=True)]
        floats = lambda x: [float(v) for v in x]  # noqa: E731
        return [
            Column("baseline_impulse", floats(base), "baseline", polar_label=LABELS["baseline"]),
            Column("ars_impulse", floats(ars), "ars", polar_label=LABELS["ars"],
                   band=(floats(low), floats(high))),
            Column("ratio", ratio(ars), "ratio", ".3f"),
            Column("ars_min_impulse", floats(low), "ars min"),
            Column("ratio_min", ratio(low), "min ratio", ".3f"),
            Column("ars_impulse_per_seed", [floats(r) for r in seeds]),
            *self._authority(result, ratio),
            *self._ppo_columns(result, ratio),
            Column("capture_point_bound", [round(float(x), 2) for x in bound], "LIP bound",
                   polar_label="capture-point bound (inverted pendulum)", dashed=True),
            Column("baseline_at_max", [bool(b >= top) for b in base]),
            Column("ars_at_max", [bool(a >= top) for a in ars]),
        ]

    def _authority(self, result: SweepResult, ratio: Any) -> list[Column]:
        """The best open-loop arm swing's largest impulse per direction, if run."""
        if not self.authority:
            return []
        survived = result.survived("open_loop")
        best = np.max([grid.largest_survived(survived[..., k], result.impulses)
                       for k in range(survived.shape[-1])], axis=0)
        return [Column("best_open_loop_impulse", [float(b) for b in best], "open loop",
                       polar_label="best arm swing held from the start (open loop)"),
                Column("ratio_open_loop", ratio(best), "open-loop ratio", ".3f")]

    def _ppo_columns(self, result: SweepResult, ratio: Any) -> list[Column]:
        """PPO's largest impulse per direction and its ratio to the arms held, if run."""
        if not self.ppo:
            return []
        best = grid.largest_survived(result.survived("ppo"), result.impulses)
        return [Column("ppo_impulse", [float(b) for b in best], "PPO",
                       polar_label=LABELS["ppo"]),
                Column("ratio_ppo", ratio(best), "PPO ratio", ".3f")]

    def meta(self, result: SweepResult) -> dict[str, Any]:
        episodes = result.trained.get("train_episodes")
        if self.per_push:
            episodes = int(np.asarray(result.outcomes["train_episodes"]).sum())
        base = grid.largest_survived(result.survived("baseline"), result.impulses)
        seeds = self.per_seed(result)
        pairs = mirror_pairs(result.directions_deg)
        with np.errstate(divide="ignore", invalid="ignore"):
            ratios = np.where(base[:, None] > 0, seeds / base[:, None], np.nan)
        extra = {"ppo": result.trained["ppo"]} if self.ppo and "ppo" in result.trained else {}
        return extra | {"train_episodes": episodes, "learners": int(seeds.shape[1]),
                "spibb_min_visits": self.s.spibb,
                "cells_below_baseline": int((seeds < base[:, None]).sum()),
                "mean_ratio_of_medians": round(float(np.nanmean(np.nanmedian(ratios, 1))), 4),
                "mirror_mismatches": int(sum((seeds[i] != seeds[j]).sum() for i, j in pairs)),
                "baseline_mirror_mismatches": int(sum(base[i] != base[j] for i, j in pairs)),
                "survived_above_first_failure": {
                    "baseline": grid.survived_above_first_failure(
                        result.survived("baseline")).tolist(),
                    "ars": [grid.survived_above_first_failure(s).tolist()
                            for s in self._seed_grids(result)]}}


def make_spec(settings: ArsSweepSettings) -> ArsSweep:
    return ArsSweep(settings)
