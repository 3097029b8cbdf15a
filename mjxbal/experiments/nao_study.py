"""The `nao` DQN study: the paper's runs (eps0 in {1.0, 0.8, 0.6, 0.4}), many more seeds
than its 5, the ad-hoc controller, and two tests past the paper: soles with the thickest
point elsewhere (does the DQN's forward bias follow the sole?) and DQN changes that might
keep the robot up longer. Every group of runs that shares an env is one vmapped,
jitted program run in segments (progress lines) until every run has its episodes."""
from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from functools import partial
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from mjxbal import dqn_loop, envs
from mjxbal.agents import dqn
from mjxbal.agents.dqn import DQNConfig
from mjxbal.batching import sharded_vmap
from mjxbal.envs.base import PushParams
from mjxbal.envs.nao import ARMS_DOWN
from mjxbal.experiments import scripted

EPS0 = (1.0, 0.8, 0.6, 0.4)
ADHOC_DT = 0.0516  # s: 300 actions in 15.7 s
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


@dataclasses.dataclass(frozen=True)
class StudySettings:
    seeds: int = 32
    episodes: int = 100         # the paper's
    max_steps: int = 6000       # control-step budget per run (the paper's runs took ~2000)
    segment: int = 500          # control steps per progress line
    starts: int = 4             # nudged starts per greedy evaluation
    eval_steps: int = 200       # the paper's Figure 7: 200 actions, 17.2 s
    adhoc_steps: int = 300      # the paper's Figure 5: 300 actions, 15.5 s
    seed: int = 0
    parts: tuple[str, ...] = ("paper", "soles", "variants")
    devices: int = 0            # JAX devices to spread the runs over (0: all)


@dataclasses.dataclass
class Group:
    """A batch of training runs that share an env: labels per row and the results."""

    env: Any
    labels: list[str]
    runs: Any                 # batched dqn_loop.DQNRun
    greedy: Any               # batched GreedyTrace, (rows, starts, ...) from the target nets
    snapshots: Any | None     # greedy traces of the snapshot nets, (picked rows, K, starts, ...)
    seconds: float


def train_group(env: Any, config: DQNConfig, hypers: Any, labels: list[str], key: jax.Array,
                s: StudySettings, log: Callable[[str], None], what: str) -> tuple[Any, float]:
    """Train one run per row of `hypers` (keys split from `key`) in segments of
    `s.segment` steps until every run has `s.episodes` episodes (or `s.max_steps`);
    returns the batched `DQNRun` and the seconds spent after compiling."""
    rows = len(labels)
    params = PushParams.make()
    # runs are independent rows: spread over the devices, each device's share in one vmap
    start = jax.jit(sharded_vmap(partial(dqn_loop.train_start, env, config, params=params,
                                         max_episodes=s.episodes), rows, s.devices))
    seg = jax.jit(sharded_vmap(partial(dqn_loop.train_segment, env, config, params=params,
                                       num_steps=s.segment, max_episodes=s.episodes),
                               rows, s.devices))
    carry = start(jax.random.split(key, rows), hypers)
    t0 = time.perf_counter()
    seg = seg.lower(carry).compile()
    log(f"{what}: compiled in {time.perf_counter() - t0:.1f} s")
    t0 = time.perf_counter()
    for i in range(-(-s.max_steps // s.segment)):
        carry = jax.block_until_ready(seg(carry))
        done = np.asarray(carry.episodes_done)
        steps = int(np.asarray(carry.env_steps).sum())
        dt = time.perf_counter() - t0
        log(f"{what}: {(i + 1) * s.segment} steps/run, episodes done {done.min()}-{done.max()} "
            f"of {s.episodes} ({rows} runs), {steps / dt:,.0f} env steps/s")
        if done.min() >= s.episodes:
            break
    return jax.vmap(dqn_loop.train_result)(carry), time.perf_counter() - t0


def _greedy(env: Any, config: DQNConfig, params: Any, key: jax.Array, s: StudySettings) -> Any:
    """Greedy rollouts of a batch of nets (leading axis) from `s.starts` nudged starts."""
    starts = jax.random.split(key, s.starts)
    one = lambda p, k: dqn_loop.evaluate_greedy(env, config, p, k, PushParams.make(),
                                                s.eval_steps)
    per_net = lambda p: jax.vmap(one, in_axes=(None, 0))(p, starts)  # noqa: E731
    rows = jax.tree.leaves(params)[0].shape[0]
    return jax.jit(sharded_vmap(per_net, rows, s.devices))(params)


def run_group(env: Any, config: DQNConfig, hypers: Any, labels: list[str], key: jax.Array,
              s: StudySettings, log: Callable[[str], None], what: str,
              snapshot_label: str | None = None) -> Group:
    """Train a group, then roll out greedily its final nets and, for the rows labelled
    `snapshot_label`, the nets saved during training (Figure 8)."""
    k_train, k_eval = jax.random.split(key)
    runs, seconds = train_group(env, config, hypers, labels, k_train, s, log, what)
    rows, k = len(labels), len(runs.snapshot_steps)
    nets = runs.target_params
    picked = np.array([i for i, lab in enumerate(labels) if lab == snapshot_label])
    if picked.size:  # final and snapshot nets in one batch: one compiled rollout
        flat = jax.tree.map(lambda x: x[picked].reshape((-1,) + x.shape[2:]), runs.snapshots)
        nets = jax.tree.map(lambda a, b: jnp.concatenate([a, b]), nets, flat)
    log(f"{what}: greedy rollouts of {jax.tree.leaves(nets)[0].shape[0]} nets ...")
    traces = _greedy(env, config, nets, k_eval, s)
    greedy = jax.tree.map(lambda x: x[:rows], traces)
    snaps = None
    if picked.size:
        snaps = jax.tree.map(lambda x: x[rows:].reshape((picked.size, k) + x.shape[1:]), traces)
    return Group(env=env, labels=labels, runs=runs, greedy=greedy, snapshots=snaps,
                 seconds=seconds)


def adhoc_traces(s: StudySettings, key: jax.Array) -> dict[str, scripted.Trace]:
    """Algorithm 1 and arms still from `s.seeds` nudged starts, `s.adhoc_steps` actions."""
    env = envs.make("nao", control_dt=ADHOC_DT)
    keys = jax.random.split(key, s.seeds)
    flags = jnp.repeat(jnp.array([True, False]), s.seeds)  # ad-hoc rows, then arms still
    both = jax.jit(sharded_vmap(
        lambda k, flag: scripted.rollout(env, k, PushParams.make(), s.adhoc_steps, "either",
                                         adhoc_flag=flag), 2 * s.seeds, s.devices))(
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


def run(s: StudySettings, log: Callable[[str], None] = print) -> dict[str, Any]:
    """Everything the figures and the JSON report need."""
    config = DQNConfig()
    key = jax.random.PRNGKey(s.seed)
    k_paper, k_soles, k_var, k_adhoc = jax.random.split(key, 4)
    out: dict[str, Any] = {"settings": dataclasses.asdict(s)}
    base_env = envs.make("nao")
    if "paper" in s.parts or "variants" in s.parts:
        # eps0 rows and the variants share the env: one program, one compile.
        rows: list[tuple[str, dict[str, float]]] = []
        if "paper" in s.parts:
            rows += [(f"eps0={e}", {"eps0": e}) for e in EPS0]
        if "variants" in s.parts:
            rows += [(name, {"eps0": 1.0} | v) for name, v in VARIANTS.items()]
        labels = [name for name, _ in rows for _ in range(s.seeds)]
        hp = [dqn.hyper(config, **v) for _, v in rows for _ in range(s.seeds)]
        hypers = jax.tree.map(lambda *x: jnp.stack(x), *hp)
        out["main"] = run_group(base_env, config, hypers, labels, k_paper, s, log,
                                "DQN (default sole)",
                                snapshot_label="eps0=1.0" if "paper" in s.parts else None)
    if "variants" in s.parts:
        env = envs.make("nao", reward_gyro=GYRO_SHAPING)
        hp = jax.tree.map(lambda *x: jnp.stack(x), *[dqn.hyper(config, 1.0)] * s.seeds)
        out["gyro"] = run_group(env, config, hp, [f"gyro shaping {GYRO_SHAPING}"] * s.seeds,
                                k_var, s, log, "DQN (gyro-shaped reward)")
    if "soles" in s.parts:
        out["soles"] = {}
        out["passive_backward_fraction"] = {}
        hp = jax.tree.map(lambda *x: jnp.stack(x), *[dqn.hyper(config, 1.0)] * s.seeds)
        for name, peak in SOLES.items():
            out["passive_backward_fraction"][name] = passive_fall_direction(peak, seed=s.seed)
            if peak == 1 / 3 and "main" in out and "paper" in s.parts:
                continue  # the default sole's eps0 = 1 runs are in "main"
            env = envs.make("nao", peak_from_heel=peak)
            out["soles"][name] = run_group(env, config, hp, [name] * s.seeds, k_soles, s, log,
                                           f"DQN (sole peak {peak:.2f} from the heel)")
    if "paper" in s.parts:
        out["adhoc"] = adhoc_traces(s, k_adhoc)
    return out
