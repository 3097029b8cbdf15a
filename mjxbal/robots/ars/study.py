"""The `ars` study: the shared learner under every reading of the paper's open choices
side by side (the readings axis), and the paper's own protocol, one table per push,
with its learning curves.

Shared readings that differ only in how pushes are drawn and how a batch updates the
table are learners of one program (`ArsSweep` variants); the others (envs x episodes,
the grid's ranges and bins, the control period) run one program each. Every reading
is evaluated on the sweep's whole grid, as the sweep does.

The default sweep's learner is chosen by a criterion written before any measuring
(`choose`), on this study's seeds (`--seed`, 1 by default); the default sweep, seed 0,
then reports it on seeds it was not chosen on."""
from __future__ import annotations

import dataclasses
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from mjxbal import envs
from mjxbal.agents import QLearningConfig
from mjxbal.envs.push import PushTask
from mjxbal.loops.rollout import constant, rollout
from mjxbal.robots.ars import authority, per_push
from mjxbal.robots.ars.settings import ArsStudySettings, ArsSweepSettings
from mjxbal.robots.ars.sweep import ArsSweep, discretiser, mirror_pairs
from mjxbal.runner import grid, readings
from mjxbal.runner import sweep as sweep_runner
from mjxbal.runner.pieces import Runner
from mjxbal.runner.readings import Reading

TRACED = frozenset({"pushes", "update", "epsilon"})   # learners of one program
BEST = {"pushes": "staircase", "update": "sequential"}
READINGS = (
    Reading("uniform + average", {"pushes": "uniform", "update": "average"},
            "the last landing's learner: pushes uniform on [0, 50] N·s, a batch's "
            "transitions in one cell averaged into one alpha step"),
    Reading("staircase + average", {"pushes": "staircase", "update": "average"},
            "pushes around each learner's own running threshold, per direction sector"),
    Reading("uniform + sequential", {"pushes": "uniform", "update": "sequential"},
            "n transitions in a cell move it as n alpha steps would"),
    Reading("staircase + sequential", dict(BEST), "both"),
    Reading("uniform + sequential, epsilon 0.03", {"pushes": "uniform", "update": "sequential",
                                                   "epsilon": 0.03},
            "less exploration (the paper gives no epsilon; 0.1 elsewhere)"),
    Reading("uniform + sequential, epsilon 0.3", {"pushes": "uniform", "update": "sequential",
                                                  "epsilon": 0.3}, "more exploration"),
    Reading("64 envs x 16 episodes", BEST | {"envs": 64, "episodes": 16},
            "the same physics budget in 4x more sequential episodes"),
    Reading("8 episodes", BEST | {"episodes": 8},
            "twice the training (256 envs x 8 episodes per learner)"),
    Reading("ranges x2", BEST | {"ranges": 2.0},
            "the grid's cells twice as wide: the near-failure region inside the grid"),
    Reading("3 bins", BEST | {"bins": 3}, "a coarser grid (6,561 states)"),
    Reading("control 50 ms", BEST | {"control_dt": 0.05},
            "the agent acts every 50 ms: gamma 0.9 then spans 0.5 s, not 0.2 s"),
)


def summary(base: np.ndarray, seeds: np.ndarray, dirs: np.ndarray) -> dict[str, Any]:
    """A reading's figures from the baseline's and its learners' largest impulses
    ((directions,), (directions, learners))."""
    ratio = seeds / base[:, None]
    median = np.median(ratio, axis=1)
    cardinal = np.isclose(np.mod(dirs, 90.0), 0.0)
    return {"directions_deg": dirs.tolist(), "baseline": base.tolist(),
            "per_learner": seeds.tolist(), "median_ratio": median.round(4).tolist(),
            "min_median_ratio": round(float(median.min()), 4),
            "mean_ratio": round(float(median.mean()), 4),
            "max_median_ratio": round(float(median.max()), 4),
            "cells_below": int((seeds < base[:, None]).sum()),
            "cells_above": int((seeds > base[:, None]).sum()),
            "learners_acting": int((seeds != base[:, None]).any(0).sum()),
            "cardinal_gain": round(float(median[cardinal].mean() - median[~cardinal].mean()), 4),
            "mirror_mismatches": int(sum((seeds[i] != seeds[j]).sum()
                                         for i, j in mirror_pairs(dirs)))}


def _run_group(settings: ArsSweepSettings, group: list[Reading], runner: Runner
               ) -> list[dict[str, Any]]:
    """One program for the group's readings (their pushes, update rules and
    exploration rates)."""
    chosen = [readings.settings_for(settings, r) for r in group]
    rules = tuple((c.pushes, c.update, c.epsilon) for c in chosen)
    spec = ArsSweep(settings, variants=rules)
    result = sweep_runner.run(spec, settings, runner)
    base = grid.largest_survived(result.survived("baseline"), result.impulses)
    seeds, k = spec.per_seed(result), settings.seeds
    dirs = np.asarray(result.directions_deg)
    env_steps = spec.steps(result)[0] // len(group)
    return [summary(base, seeds[:, v * k:(v + 1) * k], dirs) | {"env_steps": int(env_steps)}
            for v in range(len(group))]


def choose(results: dict[str, dict[str, Any]]) -> str:
    """The criterion, fixed before measuring: no learner x direction cell below the
    arms held; then the highest minimum over directions of the median ratio; then the
    highest mean ratio; then the fewest env steps."""
    return max(results, key=lambda n: (results[n]["cells_below"] == 0,
                                       results[n]["min_median_ratio"],
                                       results[n]["mean_ratio"], -results[n]["env_steps"]))


@dataclasses.dataclass
class ArsStudy:
    """What the report writes: each shared reading's figures, the chosen one, and the
    per-push protocol's cells and curves."""

    settings: ArsStudySettings
    shared: dict[str, dict[str, Any]]
    chosen: str | None
    per_push: dict[str, Any] | None
    authority: dict[str, Any] | None = None


def run(settings: ArsStudySettings, runner: Runner) -> ArsStudy:
    # the readings change the last landing's learner (uniform pushes, averaged updates,
    # epsilon 0.1), whatever the sweep's defaults are now
    sweep_settings = ArsSweepSettings(seed=settings.seed, seeds=settings.seeds,
                                      devices=settings.devices, pushes="uniform",
                                      update="average", epsilon=0.1)
    shared, chosen = {}, None
    if "shared" in settings.parts:
        shared = readings.run(READINGS, sweep_settings, runner, _run_group, TRACED)
        chosen = choose(shared)
        runner.log(f"chosen by the criterion: {chosen}")
    pp = au = None
    if "per-push" in settings.parts or "authority" in settings.parts:
        env = envs.make("ars")
        dirs = np.arange(0.0, 180.0 + 1e-6, 360.0 / sweep_settings.directions)
        base = _baseline(env, sweep_settings, dirs, runner)
        if "authority" in settings.parts:
            push_step = int(round(float(PushTask.make().time) / env.dt))
            starts = np.array([0, push_step, push_step + 1, push_step + 2])
            au = authority.measure(env, dirs, base, 4, starts, runner)
        if "per-push" in settings.parts:
            pp = _per_push(settings, sweep_settings, env, dirs, base, runner)
    return ArsStudy(settings=settings, shared=shared, chosen=chosen, per_push=pp, authority=au)


def _baseline(env: Any, s: ArsSweepSettings, dirs_deg: np.ndarray, runner: Runner
              ) -> np.ndarray:
    """The arms-held largest impulse in each of `dirs_deg`, on the sweep's impulses."""
    imps = np.arange(1, int(s.max_impulse / s.resolution) + 1) * s.resolution
    d, i = np.meshgrid(np.deg2rad(dirs_deg), imps, indexing="ij")
    tasks = jax.vmap(PushTask.make)(jnp.asarray(d.ravel()), jnp.asarray(i.ravel()))
    keys = jax.random.split(jax.random.PRNGKey(0), d.size)

    def block(_, task, key):
        return jax.vmap(lambda t, k: rollout(env, constant(0), k, t, env.max_steps).survived)(
            task, key)

    ok = runner.blocks("baseline", "baseline block", block, None, (tasks, keys), 256,
                       env.max_steps)
    return grid.largest_survived(np.asarray(ok).reshape(d.shape), imps)


def _per_push(st: ArsStudySettings, s: ArsSweepSettings, env: Any, dirs: np.ndarray,
              base: np.ndarray, runner: Runner) -> dict[str, Any]:
    """Each folded direction's threshold `base` and the impulses above it, one table
    per (cell, seed), learned by one env; the greedy policy's survival every few
    episodes."""
    offsets = np.arange(st.per_push_above + 1)
    shape = (dirs.size, offsets.size, st.per_push_seeds)
    d = np.broadcast_to(np.deg2rad(dirs)[:, None, None], shape).ravel()
    imp = np.broadcast_to((base[:, None] + offsets * s.resolution)[:, :, None], shape).ravel()
    tasks = jax.vmap(PushTask.make)(jnp.asarray(d), jnp.asarray(imp))
    keys = jax.random.split(jax.random.fold_in(jax.random.PRNGKey(st.seed), 2), d.size)
    disc = discretiser(env, 3)
    points = st.per_push_episodes // st.per_push_every
    carry = jax.jit(lambda t, k: per_push.init(env, disc, t, k, points, env.config.reward_fail)
                    )(tasks, keys)

    def seg(c, i):
        return per_push.segment(env, disc, QLearningConfig(), c, tasks, keys, i,
                                st.per_push_every,
                                st.chunk, st.devices)

    runner.log(f"per-push: {d.size} tables ({dirs.size} directions x {offsets.size} "
               f"impulses x {st.per_push_seeds} seeds), {st.per_push_episodes} episodes each")
    carry = runner.sequence("per_push", "per-push curve point", seg, carry, points,
                            d.size * st.per_push_every * env.max_steps)
    ok = np.asarray(carry.survived).reshape(shape + (points,)) > 0.5
    return {"directions_deg": dirs.tolist(), "baseline": base.tolist(),
            "offsets": (offsets * s.resolution).tolist(), "survived": ok,
            "episodes": np.asarray(carry.episodes).reshape(shape + (points,)),
            "every": st.per_push_every, "seeds": st.per_push_seeds}
