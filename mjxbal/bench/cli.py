"""`python -m mjxbal.bench [--robot ars] [--sizes 64,256,...] [--json PATH] [--plot PATH]`

For each batch size: physics steps per second of mjxbal's jitted training loop for the
robot (ars: Q-learning with the env's leg controller, push, features, rewards, act and
update; nao: DQN runs, each with its env, replay memory and gradient steps), of native
MuJoCo on the same MJCF doing the same work (each control period of recorded MJX worlds
replayed from the state MJX reached, `bench.replay`; `--native hold`: the start pose
under a PD hold), their ratio, the loop's first-call compile time, and the process's
peak memory so far. Timings live here, never in tests.
"""
from __future__ import annotations

import argparse
import os
import time
from typing import Sequence

from mjxbal import command, robots, settings
from mjxbal.bench.throughput import bench_size, control_steps_for

PROG = "python -m mjxbal.bench"
MAX_BATCH = 1 << 20   # worlds in one batch
WORLD_BYTES = 256 << 10  # one world's physics data, its copies and the learner's share, generously
PLATFORMS = {"auto": None, "cpu": "cpu", "gpu": "cuda"}   # --platform -> jax_platforms


def plot(path: str, robot: str, rows: list[dict]) -> None:
    from mjxbal.files import pyplot, save_figure

    b = [r["batch"] for r in rows]
    fig, ax = pyplot().subplots(figsize=(6, 4))
    ax.loglog(b, [r["mjx_physics_steps_per_s"] for r in rows], "o-", label="MJX (mjxbal train loop)")
    ax.loglog(b, [r["native_physics_steps_per_s"] for r in rows], "s-", label="native MuJoCo (batch.Batch)")
    ax.set_xlabel("batch size (worlds)")
    ax.set_ylabel("physics steps / s")
    ax.set_title(f"{robot}: stepping speed on this CPU")
    ax.legend()
    ax.grid(True, which="both", alpha=0.3)
    save_figure(fig, path)


def parser() -> argparse.ArgumentParser:
    """The bench's flags, every number checked against its bounds as it is parsed."""
    p = command.OneLineParser(prog=PROG, description=__doc__.split("\n\n")[1])
    p.add_argument("--robot", default="ars", help=f"one of: {', '.join(robots.with_job('has_bench'))}")
    command.add_number(p, "--sizes", int, None, "comma-separated batch sizes (default "
                       "64,256,1024,4096,8192; with --profile 1024)", positive=True,
                       maximum=MAX_BATCH, many=True)
    p.add_argument("--profile", action="store_true",
                   help="time each stage of one physics step, MJX against native MuJoCo's "
                        "own timers, both on the recorded worlds (standing ones with --native hold; "
                        "--robot may list several, comma-separated)")
    p.add_argument("--first-step", action="store_true",
                   help="a fresh interpreter's time to its first vmapped step, plain "
                        "jax.jit(jax.vmap) against mjxbal.loops.jit_vmap, one cold run and "
                        "--repeats warm ones each (--sizes: one batch, default 32)")
    command.add_number(p, "--chunk", int, 0, "envs per vmapped chunk on each device (0: "
                       f"the robot's sweep default, {settings.GridSettings.chunk} for a robot with no "
                       "sweep)",
                       minimum=0, maximum=MAX_BATCH)
    command.add_number(p, "--devices", int, 0, "JAX devices for MJX (0: all; on a CPU, one "
                       "per core)", minimum=0, maximum=settings.DEVICES_MAX)
    command.add_number(p, "--repeats", int, 2, "timed runs per engine, taken in turns; the "
                       "best of each is kept", positive=True, maximum=100)
    command.add_number(p, "--processes", int, 1, "N > 1: MJX alone on 1 process x 1 device, "
                       "1 process x N devices and N processes x 1 device (jax.distributed "
                       "on localhost), side by side", positive=True, maximum=64)
    p.add_argument("--native", choices=("replay", "hold", "both"), default="replay",
                   help="native MuJoCo's work: replay (each control period of recorded MJX "
                        "worlds from the state MJX reached, with its controls and pushes), "
                        "hold (the start pose under a PD hold, no push), or both in the "
                        "same turns (the ratio against the hold as a last column)")
    p.add_argument("--platform", choices=sorted(PLATFORMS), default="auto",
                   help="where MJX runs: auto (what JAX finds), cpu, or gpu (needs a CUDA "
                        "jaxlib); native MuJoCo always runs on the CPU")
    p.add_argument("--json", default=None, help="write the figures to this JSON file")
    p.add_argument("--plot", default=None, help="draw steps/s against batch size to this PNG")
    p.add_argument("--mjx-only", action="store_true", help=argparse.SUPPRESS)
    command.add_console_flags(p)
    command.add_cluster_flags(p)
    return p


def sweep_chunk(robot: str) -> int:
    """The chunk `robot`'s sweep runs at by default, so that the bench times the loop as
    the sweep steps it; the grid's default for a robot with no sweep."""
    sweep = robots.get(robot).sweep_settings
    return (sweep or settings.GridSettings)().chunk


def use_platform(platform: str) -> None:
    """Point JAX at `platform` before its backends start; UsageError (one line) when JAX
    has no such backend here (a CPU-only jaxlib asked for the GPU)."""
    name = PLATFORMS[platform]
    if name is None:
        return
    import jax

    jax.config.update("jax_platforms", name)
    if name == "cpu":
        return
    try:
        jax.devices()
    except Exception as e:   # noqa: BLE001 (jax raises RuntimeError or AssertionError)
        first = (str(e).strip().splitlines() or [type(e).__name__])[0]
        raise command.UsageError(f"--platform {platform}: JAX finds no such backend here "
                                 f"({first[:160]}; a CUDA jaxlib is needed)") from None


def checked(argv: Sequence[str] | None) -> tuple[argparse.Namespace, list[int]]:
    """Parsed flags and batch sizes; UsageError on bad input (before JAX is imported)."""
    command.check_stack()
    p = parser()
    args = p.parse_args(argv)
    if args.profile and args.native == "both":
        raise command.UsageError("--native both: not with --profile (replay or hold)")
    if args.first_step and (args.profile or args.processes > 1):
        raise command.UsageError("--first-step: not with --profile or --processes")
    if args.first_step and args.sizes and len(args.sizes) != 1:
        raise command.UsageError("--first-step: one batch size")
    default = (32,) if args.first_step else (1024,) if args.profile else (64, 256, 1024, 4096, 8192)
    sizes = list(args.sizes or default)
    args.robots = [r.strip() for r in args.robot.split(",") if r.strip()]
    for robot in args.robots:
        if robot not in robots.with_job("has_bench"):
            raise command.UsageError(robots.unknown(robot))
    if len(args.robots) != 1 and not args.profile:
        raise command.UsageError("--robot: one robot, unless --profile")
    args.chunk = args.chunk or sweep_chunk(args.robots[0])
    command.cluster_from(args)
    use_platform(args.platform)
    for problem in (settings.device_problem(args.devices),
                    settings.memory_problem(max(sizes) * WORLD_BYTES,
                                            f"a batch of {max(sizes):,} worlds")):
        if problem:
            raise command.UsageError(problem)
    for path in (args.json, args.plot):
        if path and not os.access(os.path.dirname(os.path.abspath(path)), os.W_OK):
            raise command.UsageError(f"cannot write {path!r}")
    return args, sizes


def native_frames(robot: str, sizes: list[int], log: command.Log) -> dict:
    """The recorded MJX worlds native replays, as many control steps as the longest
    size's run (`bench.replay.record`)."""
    from mjxbal.bench import replay

    t0 = time.perf_counter()
    frames = replay.record(robot, max(map(control_steps_for, sizes)))
    log(f"native replays {replay.RECORD_WORLDS} recorded MJX worlds (recorded in "
        f"{time.perf_counter() - t0:.0f} s)")
    return frames


def run_bench(args: argparse.Namespace, sizes: list[int], n_dev: int, log: command.Log) -> str:
    """Every batch size in turn, a row printed as each finishes; returns the summary."""
    import jax

    from mjxbal.bench import native
    from mjxbal.console import progress

    replaying = args.native != "hold" and not args.mjx_only
    frames = native_frames(args.robots[0], sizes, log) if replaying else None
    print(f"MJX on {n_dev} {jax.devices()[0].platform.upper()} device(s), chunk {args.chunk}; "
          "native MuJoCo on "
          f"{native.threads()} threads ({args.native})", flush=True)
    print(f"{'batch':>6} {'MJX steps/s':>12} {'native steps/s':>15} {'MJX/native':>10} "
          f"{'compile s':>9} {'peak MiB':>9}" + ("  vs hold" if args.native == "both" else "")
          + f"   (physics steps; robot {args.robot})", flush=True)
    if args.mjx_only:   # one process of `--processes`: MJX alone, figures to --json
        rows = [bench_size(args.robots[0], b, args.chunk, n_dev, args.repeats, False)
                for b in sizes]
        if args.json and jax.process_index() == 0:
            from mjxbal.files import write_json
            write_json(args.json, {"rows": rows})
        return f"process {jax.process_index()}: done"
    rows = []
    shown = progress(log, "batch size", len(sizes), 0)
    try:
        for i, batch in enumerate(sizes):
            t0 = time.perf_counter()
            r = bench_size(args.robots[0], batch, args.chunk, n_dev, args.repeats,
                           frames=frames, hold_too=args.native == "both")
            rows.append(r)
            hold = r.get("ratio_mjx_over_native_hold")
            print(f"{r['batch']:>6} {r['mjx_physics_steps_per_s']:>12.0f} "
                  f"{r['native_physics_steps_per_s']:>15.0f} {r['ratio_mjx_over_native']:>10.3f} "
                  f"{r['compile_s']:>9.1f} {r['peak_rss_mib']:>9.0f}"
                  + (f" {hold:>8.3f}" if hold is not None else ""), flush=True)
            shown.tick(time.perf_counter() - t0, i)
    finally:
        shown.close()
    if args.json:
        from mjxbal.files import write_json
        write_json(args.json, {"robot": args.robot, "rows": rows, "versions": command.versions()})
    if args.plot:
        plot(args.plot, args.robot, rows)
    best = max(rows, key=lambda r: r["ratio_mjx_over_native"])
    return f"best ratio {best['ratio_mjx_over_native']:.3f} at batch {best['batch']}"


def main(argv: Sequence[str] | None = None) -> int:
    try:
        args, sizes = checked(argv)
    except command.UsageError as e:
        return command.fail(PROG, str(e))
    from mjxbal.bench.processes import run_processes

    job = run_profile if args.profile else run_processes if args.processes > 1 else \
        run_first_step if args.first_step else run_bench
    # no persistent compile cache here: the compile times are real
    return command.run_job(PROG, args.devices, lambda n_dev, log: job(args, sizes, n_dev, log),
                           args, compile_cache=False)


def run_profile(args: argparse.Namespace, sizes: list[int], n_dev: int, log: command.Log) -> str:
    """The stage profile of every robot asked for, at every size; printed as it goes."""
    from mjxbal.bench import profile

    found = []
    for robot in args.robots:
        _, env = robots.part(robot, "bench").training_loop(sizes[0], 1, args.chunk, 1)
        frames = native_frames(robot, sizes, log) if args.native == "replay" else None
        for batch in sizes:
            log(f"profiling {robot} at {batch} worlds (compiling each stage) ...")
            found.append(profile.profile(robot, env, batch, control_steps_for(batch), frames))
            print(found[-1]["table"] + "\n", flush=True)
    if args.json:
        from mjxbal.files import write_json
        write_json(args.json, {"profiles": found, "versions": command.versions()})
    return f"profiled {', '.join(args.robots)} at {', '.join(map(str, sizes))} worlds"



def run_first_step(args: argparse.Namespace, sizes: list[int], n_dev: int, log: command.Log) -> str:
    """The first-step table (`bench.first_step`), printed and written to --json."""
    from mjxbal.bench import first_step

    log(f"{args.robot}: fresh interpreters, {len(first_step.WAYS)} x {1 + args.repeats} runs ...")
    rows = first_step.first_steps(args.robot, sizes[0], args.repeats)
    print(first_step.table(args.robot, sizes[0], rows), flush=True)
    if args.json:
        from mjxbal.files import write_json
        write_json(args.json, {"robot": args.robot, "first_step": rows,
                               "versions": command.versions()})
    warm = {w: min(r["first_step_s"] for r in rows if r["way"] == w and r["warm"])
            for w in first_step.WAYS} if args.repeats else {}
    return ", ".join(f"warm first step {s:.1f} s with {w}" for w, s in warm.items()) or "done"
