"""`python -m mjxbal.bench [--robot ars] [--sizes 64,256,...] [--json PATH] [--plot PATH]`

For each batch size: physics steps per second of mjxbal's jitted training loop for the
robot (ars: Q-learning with the env's leg controller, push, features, rewards, act and
update; nao: DQN runs, each with its env, replay memory and gradient steps), of native
MuJoCo on the same MJCF, their ratio, the loop's first-call compile time, and the
process's peak memory so far. Timings live here, never in tests.
"""
from __future__ import annotations

import argparse
import os
import sys
import time
from functools import partial
from typing import Sequence

from mjxbal.envs import ROBOTS


def peak_rss_mib() -> float:
    """Peak resident memory of this process so far (VmHWM), MiB."""
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) / 1024
    except OSError:
        pass
    import resource
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def control_steps_for(batch: int) -> int:
    """Enough control steps that each timed run does ~40k env steps of work."""
    return max(5, min(50, 40_000 // batch))


def _dqn_loop(env, batch: int, n_control: int, chunk: int, devices: int):
    """`batch` independent DQN runs (one env each, the paper's recipe) for `n_control`
    control steps, spread over the devices in vmapped chunks: the nao training loop of
    the experiments."""
    import jax
    import jax.numpy as jnp

    from mjxbal import dqn_loop
    from mjxbal.agents.dqn import DQNConfig
    from mjxbal.batching import sharded_vmap
    from mjxbal.envs.base import PushParams

    one = partial(dqn_loop.train_dqn, env, DQNConfig(), params=PushParams.make(),
                  num_steps=n_control, max_episodes=10_000)
    runs = sharded_vmap(lambda k, e: one(k, e).env_steps, chunk, devices)
    return lambda key: runs(jax.random.split(key, batch), jnp.ones(batch))


def bench_size(robot: str, batch: int, chunk: int, devices: int, repeats: int = 2) -> dict:
    import jax

    from mjxbal import envs, loops
    from mjxbal.bench import native
    from mjxbal.sweep.ars import discretiser, random_push

    env = envs.make(robot)
    n_control = control_steps_for(batch)
    if robot == "nao":
        train = _dqn_loop(env, batch, n_control, chunk, devices)
    else:
        train = partial(loops.train_q, env, discretiser(env, 5), loops.QLearningConfig(),
                        params_fn=random_push(40.0),
                        num_envs=batch, num_steps=n_control, chunk_size=chunk,
                        q_init=env.config.reward_fail, devices=devices)
    key = jax.random.PRNGKey(0)
    t0 = time.perf_counter()
    compiled = jax.jit(train).lower(key).compile()
    compile_s = time.perf_counter() - t0
    jax.block_until_ready(compiled(key))  # warm the buffers
    # The two engines take turns, `repeats` times, and each keeps its best time: on a
    # shared machine a slow spell then hits both, not one, and the ratio stays honest.
    physics = batch * n_control * env.n_substeps
    mjx_s, native_rate = float("inf"), 0.0
    for r in range(repeats):
        t0 = time.perf_counter()
        jax.block_until_ready(compiled(jax.random.PRNGKey(1 + r)))
        mjx_s = min(mjx_s, time.perf_counter() - t0)
        rate, _ = native.steps_per_second(env.mj_model, batch, n_control, env.n_substeps)
        native_rate = max(native_rate, rate)
    mjx_rate = physics / mjx_s
    return {"batch": batch, "control_steps": n_control, "chunk": min(chunk, batch),
            "mjx_physics_steps_per_s": round(mjx_rate, 1),
            "mjx_env_steps_per_s": round(mjx_rate / env.n_substeps, 1),
            "native_physics_steps_per_s": round(native_rate, 1),
            "ratio_mjx_over_native": round(mjx_rate / native_rate, 4),
            "compile_s": round(compile_s, 2), "peak_rss_mib": round(peak_rss_mib(), 1),
            "native_threads": native.threads(), "mjx_devices": devices, "repeats": repeats}


def plot(path: str, robot: str, rows: list[dict]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import io

    import matplotlib.pyplot as plt

    from mjxbal.sweep.output import atomic_write

    b = [r["batch"] for r in rows]
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.loglog(b, [r["mjx_physics_steps_per_s"] for r in rows], "o-", label="MJX (mjxbal train loop)")
    ax.loglog(b, [r["native_physics_steps_per_s"] for r in rows], "s-", label="native MuJoCo (batch.Batch)")
    ax.set_xlabel("batch size (worlds)")
    ax.set_ylabel("physics steps / s")
    ax.set_title(f"{robot}: stepping speed on this CPU")
    ax.legend()
    ax.grid(True, which="both", alpha=0.3)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
    plt.close(fig)
    atomic_write(path, buf.getvalue())


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m mjxbal.bench", description=__doc__.split("\n\n")[1])
    p.add_argument("--robot", default="ars", help=f"one of: {', '.join(ROBOTS)}")
    p.add_argument("--sizes", default="64,256,1024,4096,8192", help="comma-separated batch sizes")
    p.add_argument("--chunk", type=int, default=256, help="envs per vmapped chunk on each device")
    p.add_argument("--devices", type=int, default=0,
                   help="JAX devices for MJX (default 0: all; on a CPU, one per core)")
    p.add_argument("--repeats", type=int, default=2,
                   help="timed runs per engine, taken in turns; the best of each is kept")
    p.add_argument("--json", default=None, help="write the figures to this JSON file")
    p.add_argument("--plot", default=None, help="draw steps/s against batch size to this PNG")
    args = p.parse_args(argv)
    try:
        sizes = [int(x) for x in args.sizes.split(",") if x.strip()]
    except ValueError:
        sizes = []
    if args.robot not in ROBOTS:
        print(f"{p.prog}: error: unknown robot {args.robot!r}; known: {', '.join(ROBOTS)}", file=sys.stderr)
        return 2
    if not sizes or min(sizes) < 1 or args.chunk < 1 or args.devices < 0 or args.repeats < 1:
        print(f"{p.prog}: error: --sizes must be positive integers, --chunk and --repeats "
              f"positive, --devices 0 (all) or positive", file=sys.stderr)
        return 2
    for path in (args.json, args.plot):
        if path and not os.access(os.path.dirname(os.path.abspath(path)), os.W_OK):
            print(f"{p.prog}: error: cannot write {path!r}", file=sys.stderr)
            return 2

    from mjxbal import devices

    try:  # one CPU device per core, as the sweep and experiments use
        n_dev = devices.start(args.devices)
    except ValueError as e:
        print(f"{p.prog}: error: --devices: {e}", file=sys.stderr)
        return 2
    import jax  # no persistent compile cache here: the compile times are real

    from mjxbal.bench import native

    print(f"MJX on {n_dev} {jax.devices()[0].platform.upper()} device(s); native MuJoCo on "
          f"{native.threads()} threads", flush=True)
    print(f"{'batch':>6} {'MJX steps/s':>12} {'native steps/s':>15} {'MJX/native':>10} "
          f"{'compile s':>9} {'peak MiB':>9}   (physics steps; robot {args.robot})", flush=True)
    rows = []
    for batch in sizes:
        r = bench_size(args.robot, batch, args.chunk, n_dev, args.repeats)
        rows.append(r)
        print(f"{r['batch']:>6} {r['mjx_physics_steps_per_s']:>12.0f} "
              f"{r['native_physics_steps_per_s']:>15.0f} {r['ratio_mjx_over_native']:>10.3f} "
              f"{r['compile_s']:>9.1f} {r['peak_rss_mib']:>9.0f}", flush=True)
    best = max(rows, key=lambda r: r["ratio_mjx_over_native"])
    print(f"best ratio {best['ratio_mjx_over_native']:.3f} at batch {best['batch']}")
    if args.json:
        from mjxbal.sweep.cli import versions
        from mjxbal.sweep.output import write_json
        write_json(args.json, {"robot": args.robot, "rows": rows, "versions": versions()})
    if args.plot:
        plot(args.plot, args.robot, rows)
    return 0
