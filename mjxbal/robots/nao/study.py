"""The `nao` study: the sole chosen by the paper's constraints (`soles`), the paper's
runs on it (eps0 in {1.0, 0.8, 0.6, 0.4}, many more seeds than its 5), the ad-hoc
controller with its scaling swept, the paper's fixed-length executions on the stand
(`execution`), the DQN variants the paper tried and some past it, and the same on
other soles as sensitivity rows. Every group of runs that shares an env is one vmapped,
jitted program run in checkpointed segments (progress lines) until every run has its
episodes."""
from __future__ import annotations

import dataclasses
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from mjxbal import envs
from mjxbal.agents import dqn
from mjxbal.agents.dqn import DQNConfig
from mjxbal.batching import sharded_vmap, stack_trees
from mjxbal.envs.contract import Env
from mjxbal.envs.nao import sole as nao_sole
from mjxbal.loops import dqn as dqn_loop
from mjxbal.loops.rollout import Trace, rollout
from mjxbal.robots.nao import execution, policies, soles
from mjxbal.robots.nao.settings import NaoStudySettings
from mjxbal.runner import readings
from mjxbal.runner.dqn_groups import train_dqn_group
from mjxbal.runner.pieces import Runner
from mjxbal.runner.readings import Reading

EPS0 = (1.0, 0.8, 0.6, 0.4)
# Soles the ad-hoc sweep also runs on (the DQN's are readings): the sensitivity rows.
OTHER_SOLES = ("one-sided (parabolas to heel and toe)", "symmetric sphere (peak mid-foot)")
ADHOC_RANGES = (0.05, 0.1, 0.2, 0.35)  # rad of torso pitch mapped onto the arms' 30 degrees
HYPER_FIELDS = ("eps0", "min_replay", "train_every", "copy_every", "double_dqn",
                "bellman_blend", "gamma")
TRACED = frozenset(HYPER_FIELDS)  # a run's `dqn.Hyper`: readings of one program
PAPER_READINGS = tuple(
    Reading(f"eps0={e}", {"eps0": e}, "Algorithm 2 as written (Fig. 9's initial rates), on the "
            "sole the paper's constraints pick, the stand's poles bouncing")
    for e in EPS0)
VARIANT_READINGS = (
    Reading("target copied every 2 steps", {"copy_every": 2},
            "'copy the weights ... to the target model more often, from every 4 steps to "
            "every 2 steps' (section 4.2), read as the target copy"),
    Reading("online net trained every 2 steps", {"train_every": 2},
            "the same sentence read as the training interval (Algorithm 2 trains every 4)"),
    Reading("warm-up 128 transitions", {"min_replay": 128},
            "the paper gives no warm-up; the recipe's 1000 costs about half the episodes"),
    Reading("double DQN", {"double_dqn": 1.0}, "past the paper"),
    Reading("standard target (blend 1, gamma 0.9, warm-up 128)",
            {"bellman_blend": 1.0, "gamma": 0.9, "min_replay": 128}, "past the paper"),
    Reading("upright bonus +0.05 within 0.05 rad", {"upright_bonus": 0.05},
            "'a small positive reward whenever the torso was ... within +-0.05' (section 4.2); "
            "its size is not given"),
    Reading("random start angles up to 0.1 rad", {"start_angle": 0.1},
            "'holding the robot at a variety of random angles' (section 5); the range is ours"),
    Reading("3x the episodes (300)", {"episode_factor": 3},
            "'higher number of episodes have been tried as well' (section 4.2)"),
    Reading("poles without bounce", {"pole_dampratio": 1.0},
            "MuJoCo's critically damped contact: the head does not bounce off a pole"),
)
SOLE_READINGS = tuple(Reading(name, {"sole": name}, "a sole that misses the paper's "
                              "constraints: the sensitivity row") for name in OTHER_SOLES)


@dataclasses.dataclass
class Group:
    """A batch of training runs that share an env: labels per row and the results."""

    env: Env
    labels: list[str]
    runs: Any                 # batched dqn_loop.DQNRun
    greedy: Any               # batched GreedyTrace, (rows, starts, ...) from the target nets
    snapshots: Any | None     # greedy traces of the snapshot nets, (picked rows, K, starts, ...)
    seconds: float
    executions: Any = None    # execution.Execution of the final nets on the stand (rows, starts, T)
    min_replay: Any = None    # each row's warm-up (transitions before the first gradient step)


def _greedy(env: Env, config: DQNConfig, params: Any, key: jax.Array,
            s: NaoStudySettings) -> Trace:
    """Greedy rollouts of a batch of nets (leading axis) from `s.starts` nudged starts."""
    starts = jax.random.split(key, s.starts)
    one = lambda p, k: dqn_loop.greedy_rollout(env, config, p, k, env.default_task(),  # noqa: E731
                                               s.eval_steps)
    per_net = lambda p: jax.vmap(one, in_axes=(None, 0))(p, starts)  # noqa: E731
    rows = jax.tree.leaves(params)[0].shape[0]
    return jax.jit(sharded_vmap(per_net, rows, s.devices))(params)


def _executions(env: Env, config: DQNConfig, params: Any, key: jax.Array,
                s: NaoStudySettings) -> execution.Execution:
    """The paper's 200-action executions of each net's greedy policy on the stand."""
    same = {f.name: getattr(env.config, f.name) for f in dataclasses.fields(env.config)}
    stand = envs.make("nao", **(same | execution.execution_env_config()))
    starts = jax.random.split(key, s.starts)
    one = lambda p, k: execution.execute(stand, dqn_loop.greedy_policy(config, p), k,  # noqa: E731
                                         s.eval_steps)
    per_net = lambda p: jax.vmap(one, in_axes=(None, 0))(p, starts)  # noqa: E731
    rows = jax.tree.leaves(params)[0].shape[0]
    return jax.jit(sharded_vmap(per_net, rows, s.devices))(params)


def run_group_dqn(runner: Runner, env: Env, config: DQNConfig, hypers: Any,
                  labels: list[str], key: jax.Array, s: NaoStudySettings, name: str,
                  snapshot_label: str | None = None) -> Group:
    """Train a group, then roll out greedily its final nets (in the training env and as
    executions on the stand) and, for the rows labelled `snapshot_label`, the nets
    saved during training (Figure 8)."""
    k_train, k_eval = jax.random.split(key)
    before = runner.run_s
    runs = train_dqn_group(runner, env, config, hypers, k_train, s.episodes, s.max_steps,
                           s.segment, s.devices, name)
    seconds = runner.run_s - before
    rows, k = len(labels), len(runs.snapshot_steps)
    nets = runs.target_params
    picked = np.array([i for i, lab in enumerate(labels) if lab == snapshot_label])
    if picked.size:  # final and snapshot nets in one batch: one compiled rollout
        flat = jax.tree.map(lambda x: x[picked].reshape((-1,) + x.shape[2:]), runs.snapshots)
        nets = jax.tree.map(lambda a, b: jnp.concatenate([a, b]), nets, flat)
    runner.log(f"{name}: greedy rollouts of {jax.tree.leaves(nets)[0].shape[0]} nets ...")
    traces = _greedy(env, config, nets, k_eval, s)
    greedy = jax.tree.map(lambda x: x[:rows], traces)
    snaps = None
    if picked.size:
        snaps = jax.tree.map(lambda x: x[rows:].reshape((picked.size, k) + x.shape[1:]), traces)
    runner.log(f"{name}: {s.eval_steps}-action executions on the stand ...")
    done = _executions(env, config, runs.target_params, k_eval, s)
    return Group(env=env, labels=labels, runs=runs, greedy=greedy, snapshots=snaps,
                 seconds=seconds, executions=done, min_replay=np.asarray(hypers.min_replay))


def adhoc_traces(s: NaoStudySettings, key: jax.Array, sole: nao_sole.Sole) -> dict[str, Trace]:
    """Algorithm 1 and arms still from `s.seeds` nudged starts, `s.adhoc_steps` actions."""
    env = policies.adhoc_env(sole=sole)
    keys = jax.random.split(key, s.seeds)
    flags = jnp.repeat(jnp.array([True, False]), s.seeds)  # ad-hoc rows, then arms still
    both = jax.jit(sharded_vmap(
        lambda k, flag: rollout(env, policies.adhoc_or_still(flag), k, env.default_task(),
                                s.adhoc_steps, keep_steps=True), 2 * s.seeds, s.devices))(
        jnp.concatenate([keys, keys]), flags)
    return {"adhoc": jax.tree.map(lambda x: x[:s.seeds], both),
            "still": jax.tree.map(lambda x: x[s.seeds:], both)}


def adhoc_sweep(s: NaoStudySettings, key: jax.Array, sole: nao_sole.Sole
                ) -> execution.Execution:
    """The ad-hoc controller's scaling swept (`ADHOC_RANGES`, then arms still as the last
    row): `s.adhoc_steps`-action executions on the stand from `s.seeds` nudged starts,
    one program per sole. Shape (ranges + 1, seeds, T)."""
    env = policies.adhoc_env(sole=sole, **execution.execution_env_config())
    keys = jax.random.split(key, s.seeds)
    ranges = jnp.asarray(ADHOC_RANGES + (1.0,), jnp.float32)
    still = jnp.arange(len(ADHOC_RANGES) + 1) == len(ADHOC_RANGES)

    def one(k, angle_range, is_still):
        policy = policies.adhoc_or_still(~is_still, angle_range)
        return execution.execute(env, policy, k, s.adhoc_steps)

    rows = len(ADHOC_RANGES) + 1
    flat = jax.jit(sharded_vmap(lambda k, r, f: one(k, r, f), rows * s.seeds, s.devices))(
        jnp.tile(keys, (rows, 1)), jnp.repeat(ranges, s.seeds), jnp.repeat(still, s.seeds))
    return jax.tree.map(lambda x: x.reshape((rows, s.seeds) + x.shape[1:]), flat)


def study_readings(s: NaoStudySettings) -> tuple[Reading, ...]:
    """The readings `s.parts` asks for, the paper's first."""
    return ((PAPER_READINGS if "paper" in s.parts else ())
            + (VARIANT_READINGS if "variants" in s.parts else ())
            + (SOLE_READINGS if "soles" in s.parts else ()))


def _env_for(s: NaoStudySettings, shapes: dict[str, nao_sole.Sole], chosen: str) -> Env:
    """The training env a reading's settings describe."""
    return envs.make("nao", sole=shapes[s.sole or chosen], pole_dampratio=s.pole_dampratio,
                     upright_bonus=s.upright_bonus, start_angle=s.start_angle)


def _hyper(config: DQNConfig, s: NaoStudySettings) -> dqn.Hyper:
    """A run's `dqn.Hyper` from a reading's settings (None = the recipe's)."""
    given = {f: getattr(s, f) for f in HYPER_FIELDS if getattr(s, f) is not None}
    return dqn.hyper(config, **given)


def _dqn_readings(s: NaoStudySettings, runner: Runner, shapes: dict[str, nao_sole.Sole],
                  chosen: str, key: jax.Array) -> dict[str, Group]:
    """Every reading's DQN runs (`s.seeds` each), groups of readings that differ only in
    the Hyper sharing one program; each reading's result is its group."""
    config = DQNConfig()
    chosen_readings = study_readings(s)

    def run_group(first: NaoStudySettings, group: list[Reading], runner: Runner) -> list[Group]:
        each = [readings.settings_for(s, r) for r in group]
        labels = [r.name for r in group for _ in range(s.seeds)]
        hypers = stack_trees([_hyper(config, e) for e in each for _ in range(s.seeds)])
        paper = PAPER_READINGS[0].name
        longer = dataclasses.replace(first, episodes=first.episodes * first.episode_factor,
                                     max_steps=first.max_steps * first.episode_factor)
        g = run_group_dqn(runner, _env_for(first, shapes, chosen), config, hypers, labels,
                          key, longer, f"DQN ({group[0].name})",
                          snapshot_label=paper if paper in labels else None)
        return [g] * len(group)

    return readings.run(chosen_readings, s, runner, run_group, TRACED)


def run(s: NaoStudySettings, runner: Runner) -> dict[str, Any]:
    """Everything the figures and the JSON report need."""
    k_dqn, k_adhoc = jax.random.split(jax.random.PRNGKey(s.seed))
    falls = [soles.passive_fall(n, shape) for n, shape in soles.candidates().items()]
    chosen = soles.choose_sole(falls)
    runner.log(f"sole chosen by the rule: {chosen.name}")
    shapes = {f.name: f.shape for f in falls}
    out: dict[str, Any] = {"settings": dataclasses.asdict(s), "passive": falls,
                           "chosen_sole": chosen.name, "readings": study_readings(s)}
    if out["readings"]:
        out["by_reading"] = _dqn_readings(s, runner, shapes, chosen.name, k_dqn)
        out["main"] = next(iter(out["by_reading"].values()))
    if "paper" in s.parts:
        out["adhoc"] = adhoc_traces(s, k_adhoc, chosen.shape)
        runner.log("ad-hoc scaling swept on each sole ...")
        out["adhoc_sweep"] = {name: adhoc_sweep(s, k_adhoc, shapes[name])
                              for name in (chosen.name,) + OTHER_SOLES}
    return out
