"""The `nao` DQN study: the paper's runs (eps0 in {1.0, 0.8, 0.6, 0.4}), many more seeds
than its 5, the ad-hoc controller, and two tests past the paper: soles with the thickest
point elsewhere (does the DQN's forward bias follow the sole?) and DQN changes that might
keep the robot up longer. Every group of runs that shares an env is one vmapped,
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
from mjxbal.batching import sharded_vmap
from mjxbal.envs.contract import Env
from mjxbal.envs.nao.env import ARMS_DOWN
from mjxbal.loops import dqn as dqn_loop
from mjxbal.loops.rollout import Trace, rollout
from mjxbal.robots.nao import policies
from mjxbal.robots.nao.settings import NaoStudySettings
from mjxbal.runner.dqn_groups import train_dqn_group
from mjxbal.runner.pieces import Runner

EPS0 = (1.0, 0.8, 0.6, 0.4)
SOLES = {"back third (paper)": 1 / 3, "middle (symmetric)": 0.5, "front third (SPEC text)": 2 / 3}
# DQN changes tried past the paper, all with eps0 = 1 (name -> Hyper overrides).
VARIANTS: dict[str, dict[str, float]] = {
    "double DQN": {"double_dqn": 1.0},
    "standard target (blend 1, gamma 0.9, warm-up 128)": {"bellman_blend": 1.0, "gamma": 0.9,
                                                          "min_replay": 128},
    "standard target + double DQN": {"bellman_blend": 1.0, "gamma": 0.9, "min_replay": 128,
                                     "double_dqn": 1.0},
}
GYRO_SHAPING = 0.1  # reward -= 0.1 |pitch rate|: the "reward shaping with the gyro" variant


@dataclasses.dataclass
class Group:
    """A batch of training runs that share an env: labels per row and the results."""

    env: Env
    labels: list[str]
    runs: Any                 # batched dqn_loop.DQNRun
    greedy: Any               # batched GreedyTrace, (rows, starts, ...) from the target nets
    snapshots: Any | None     # greedy traces of the snapshot nets, (picked rows, K, starts, ...)
    seconds: float


def _greedy(env: Env, config: DQNConfig, params: Any, key: jax.Array,
            s: NaoStudySettings) -> Trace:
    """Greedy rollouts of a batch of nets (leading axis) from `s.starts` nudged starts."""
    starts = jax.random.split(key, s.starts)
    one = lambda p, k: dqn_loop.greedy_rollout(env, config, p, k, env.default_task(),  # noqa: E731
                                               s.eval_steps)
    per_net = lambda p: jax.vmap(one, in_axes=(None, 0))(p, starts)  # noqa: E731
    rows = jax.tree.leaves(params)[0].shape[0]
    return jax.jit(sharded_vmap(per_net, rows, s.devices))(params)


def run_group(runner: Runner, env: Env, config: DQNConfig, hypers: Any, labels: list[str],
              key: jax.Array, s: NaoStudySettings, name: str,
              snapshot_label: str | None = None) -> Group:
    """Train a group, then roll out greedily its final nets and, for the rows labelled
    `snapshot_label`, the nets saved during training (Figure 8)."""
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
    return Group(env=env, labels=labels, runs=runs, greedy=greedy, snapshots=snaps,
                 seconds=seconds)


def adhoc_traces(s: NaoStudySettings, key: jax.Array) -> dict[str, Trace]:
    """Algorithm 1 and arms still from `s.seeds` nudged starts, `s.adhoc_steps` actions."""
    env = policies.adhoc_env()
    keys = jax.random.split(key, s.seeds)
    flags = jnp.repeat(jnp.array([True, False]), s.seeds)  # ad-hoc rows, then arms still
    both = jax.jit(sharded_vmap(
        lambda k, flag: rollout(env, policies.adhoc_or_still(flag), k, env.default_task(),
                                s.adhoc_steps, keep_steps=True), 2 * s.seeds, s.devices))(
        jnp.concatenate([keys, keys]), flags)
    return {"adhoc": jax.tree.map(lambda x: x[:s.seeds], both),
            "still": jax.tree.map(lambda x: x[s.seeds:], both)}


def passive_fall_direction(peak: float, n: int = 64, seconds: float = 8.0,
                           seed: int = 0) -> float:
    """Fraction of nudged starts, arms still, that fall backward, for a sole variant.
    Native MuJoCo on the same model: nothing to compile for a few hundred rollouts."""
    import mujoco

    env = envs.make("nao", peak_from_heel=peak)
    m = env.mj_model
    rates = np.random.default_rng(seed).uniform(-1, 1, n) * env.config.init_rate
    backward = 0
    d = mujoco.MjData(m)
    for rate in rates:
        mujoco.mj_resetData(m, d)
        d.ctrl[:] = ARMS_DOWN
        d.qvel[env.pitch_dof] = rate
        pitch = 0.0
        for _ in range(int(seconds / m.opt.timestep)):
            mujoco.mj_step(m, d)
            z = d.xmat[env.torso].reshape(3, 3)[:, 2]
            pitch = float(np.arctan2(z[0], z[2]))
            if abs(pitch) > env.config.fall_angle:
                break
        backward += pitch < -env.config.fall_angle
    return backward / n


def _main_rows(s: NaoStudySettings) -> list[tuple[str, dict[str, float]]]:
    """The rows of the default-sole group: eps0 settings and DQN variants (one program)."""
    rows: list[tuple[str, dict[str, float]]] = []
    if "paper" in s.parts:
        rows += [(f"eps0={e}", {"eps0": e}) for e in EPS0]
    if "variants" in s.parts:
        rows += [(name, {"eps0": 1.0} | v) for name, v in VARIANTS.items()]
    return rows


def _stack(hypers: list[dqn.Hyper]) -> dqn.Hyper:
    return jax.tree.map(lambda *x: jnp.stack(x), *hypers)


def run(s: NaoStudySettings, runner: Runner) -> dict[str, Any]:
    """Everything the figures and the JSON report need."""
    config = DQNConfig()
    k_paper, k_soles, k_var, k_adhoc = jax.random.split(jax.random.PRNGKey(s.seed), 4)
    out: dict[str, Any] = {"settings": dataclasses.asdict(s)}
    paper_rows = _stack([dqn.hyper(config, 1.0)] * s.seeds)
    if rows := _main_rows(s):
        labels = [name for name, _ in rows for _ in range(s.seeds)]
        hypers = _stack([dqn.hyper(config, **v) for _, v in rows for _ in range(s.seeds)])
        out["main"] = run_group(runner, envs.make("nao"), config, hypers, labels, k_paper, s,
                                "DQN (default sole)",
                                snapshot_label="eps0=1.0" if "paper" in s.parts else None)
    if "variants" in s.parts:
        env = envs.make("nao", reward_gyro=GYRO_SHAPING)
        out["gyro"] = run_group(runner, env, config, paper_rows,
                                [f"gyro shaping {GYRO_SHAPING}"] * s.seeds, k_var, s,
                                "DQN (gyro-shaped reward)")
    if "soles" in s.parts:
        out["soles"], out["passive_backward_fraction"] = {}, {}
        for name, peak in SOLES.items():
            out["passive_backward_fraction"][name] = passive_fall_direction(peak, seed=s.seed)
            if peak == 1 / 3 and "main" in out and "paper" in s.parts:
                continue  # the default sole's eps0 = 1 runs are in "main"
            env = envs.make("nao", peak_from_heel=peak)
            out["soles"][name] = run_group(runner, env, config, paper_rows, [name] * s.seeds,
                                           k_soles, s, f"DQN (sole peak {peak:.2f} from the heel)")
    if "paper" in s.parts:
        out["adhoc"] = adhoc_traces(s, k_adhoc)
    return out
