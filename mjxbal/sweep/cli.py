"""`python -m mjxbal.sweep`: the impulse-range sweep of one robot, written as
sweep.csv, sweep.json and polar.png under --out, with the table printed."""
from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from typing import Sequence

from mjxbal.envs import ROBOTS
from mjxbal.sweep import settings as ars_settings

# Per-robot defaults of the flags whose sensible size differs between robots.
ROBOT_DEFAULTS = {"ars": {"resolution": 1.0, "max_impulse": 50.0, "episodes": 4},
                  "nao": {"resolution": 0.1, "max_impulse": 3.0, "episodes": 100}}


class UsageError(Exception):
    """Bad input: reported as one line, exit code 2."""


class OneLineParser(argparse.ArgumentParser):
    """argparse that reports bad input as a single line (no usage dump), exit code 2."""

    def error(self, message: str):  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {message} (see --help)\n")


def parser() -> argparse.ArgumentParser:
    d = ars_settings.SweepSettings()
    p = OneLineParser(
        prog="python -m mjxbal.sweep",
        description="Largest push impulse survived per direction, baseline vs learned.")
    p.add_argument("--robot", default="ars", help=f"one of: {', '.join(ROBOTS)}")
    p.add_argument("--directions", type=int, default=d.directions,
                   help="push directions, evenly spaced (default 12: every 30 deg)")
    p.add_argument("--resolution", type=float, default=None,
                   help="impulse step, N·s (default ars 1.0, nao 0.1)")
    p.add_argument("--max-impulse", type=float, default=None,
                   help="largest impulse tried, N·s (default ars 50, nao 3)")
    p.add_argument("--episodes", type=int, default=None,
                   help="ars: training episodes per env (shared) or per push cell (per-push), "
                        "default 4; nao: DQN training episodes per seed, default 100")
    p.add_argument("--seeds", type=int, default=8, help="nao: DQN runs trained (default 8)")
    p.add_argument("--envs", type=int, default=d.envs, help="parallel envs of the shared protocol")
    p.add_argument("--bins", type=int, default=None,
                   help="discretiser cells per feature (default 5 for shared, 3 for per-push, "
                        "whose one table per cell must fit in memory)")
    p.add_argument("--chunk", type=int, default=d.chunk, help="envs per vmapped chunk")
    p.add_argument("--seed", type=int, default=d.seed)
    p.add_argument("--devices", type=int, default=d.devices,
                   help="JAX devices to spread pushes, envs and seeds over (default 0: all; "
                        "on a CPU, one device per core)")
    p.add_argument("--policy", default=d.policy, choices=ars_settings.POLICIES,
                   help="shared: one Q-table over random pushes (default); "
                        "per-push: the paper's one table per push setting")
    p.add_argument("--out", default=None, help="output folder (default results/<robot>/)")
    p.add_argument("--resume", action="store_true",
                   help="continue an interrupted sweep from the checkpoint in --out")
    return p


def validate(args: argparse.Namespace) -> None:
    if args.robot not in ROBOTS:
        raise UsageError(f"unknown robot {args.robot!r}; known: {', '.join(ROBOTS)}")
    if args.robot not in ROBOT_DEFAULTS:
        raise UsageError(f"robot {args.robot!r} has no sweep yet")
    for name in ("directions", "episodes", "envs", "bins", "chunk", "seeds"):
        if getattr(args, name) < 1:
            raise UsageError(f"--{name} must be a positive integer, got {getattr(args, name)}")
    if args.devices < 0:
        raise UsageError(f"--devices must be 0 (all) or positive, got {args.devices}")
    if not args.resolution > 0:
        raise UsageError(f"--resolution must be positive, got {args.resolution}")
    if not args.max_impulse >= args.resolution:
        raise UsageError(f"--max-impulse ({args.max_impulse}) must be at least "
                         f"--resolution ({args.resolution})")
    need = ars_settings.table_bytes(settings_from(args)) if args.robot == "ars" else 0
    if need > ars_settings.MAX_TABLE_BYTES:
        raise UsageError(f"--bins {args.bins} with --policy {args.policy} needs "
                         f"{need / 2**30:.1f} GiB of Q-tables (limit "
                         f"{ars_settings.MAX_TABLE_BYTES / 2**30:.0f}); use fewer bins or a coarser grid")
    out = args.out
    try:
        os.makedirs(out, exist_ok=True)
        probe = os.path.join(out, ".write-test")
        with open(probe, "w"):
            pass
        os.unlink(probe)
    except OSError as e:
        raise UsageError(f"cannot write to --out {out!r}: {e.strerror or e}") from None


def settings_from(args: argparse.Namespace) -> ars_settings.SweepSettings:
    return ars_settings.SweepSettings(
        directions=args.directions, resolution=args.resolution, max_impulse=args.max_impulse,
        episodes=args.episodes, envs=args.envs, seed=args.seed, policy=args.policy,
        bins=args.bins, chunk=args.chunk, devices=args.devices)


def versions() -> dict[str, str]:
    import importlib.metadata as md

    out = {"python": platform.python_version()}
    for pkg in ("jax", "jaxlib", "mujoco", "mujoco-mjx", "flax", "optax", "mjxbal"):
        try:
            out[pkg] = md.version(pkg)
        except md.PackageNotFoundError:
            out[pkg] = "not installed"
    return out


def main(argv: Sequence[str] | None = None) -> int:
    p = parser()
    args = p.parse_args(argv)
    if args.out is None:
        args.out = os.path.join("results", args.robot)
    if args.bins is None:
        args.bins = 5 if args.policy == "shared" else 3
    defaults = ROBOT_DEFAULTS.get(args.robot, ROBOT_DEFAULTS["ars"])
    for name, value in defaults.items():
        if getattr(args, name) is None:
            setattr(args, name, value)
    try:
        validate(args)
    except UsageError as e:
        print(f"{p.prog}: error: {e}", file=sys.stderr)
        return 2

    from mjxbal import compile_cache, devices

    try:  # one CPU device per core: each runs its share of the batch on its own core
        devices.start(args.devices)
    except ValueError as e:
        print(f"{p.prog}: error: --devices: {e}", file=sys.stderr)
        return 2
    from mjxbal.sweep import ars as ars_sweep  # after validation: these import jax
    from mjxbal.sweep import grid, output

    # Reuse compiled programs across runs (the first run compiles for about a minute).
    compile_cache.enable()

    settings = settings_from(args)
    t0 = time.perf_counter()
    log = lambda msg: print(f"[{time.perf_counter() - t0:6.1f} s] {msg}", file=sys.stderr, flush=True)  # noqa: E731
    from mjxbal.sweep.checkpoint import SettingsMismatch

    if args.robot == "nao":
        from mjxbal.sweep import nao_report
        return nao_report.main(args, log, t0, versions())
    try:
        result = ars_sweep.run(settings, args.out, args.resume, log)
    except SettingsMismatch as e:
        print(f"{p.prog}: error: {e}", file=sys.stderr)
        return 2
    wall = time.perf_counter() - t0

    ranges = {c: grid.largest_survived(result.survived[c], result.impulses)
              for c in ars_sweep.CONTROLLERS}
    above = {c: grid.survived_above_first_failure(result.survived[c])
             for c in ars_sweep.CONTROLLERS}
    rows = []
    for i, deg in enumerate(result.directions_deg):
        base, ars = float(ranges["baseline"][i]), float(ranges["ars"][i])
        rows.append({"direction_deg": float(deg), "baseline_impulse": base,
                     "ars_impulse": ars,
                     "ratio": round(ars / base, 4) if base > 0 else None,
                     "capture_point_bound": round(float(result.capture_bound[i]), 2),
                     "baseline_at_max": bool(base >= result.impulses[-1]),
                     "ars_at_max": bool(ars >= result.impulses[-1])})
    meta = {
        "seed": args.seed, "policy": args.policy, "episodes": args.episodes,
        "envs": args.envs if args.policy == "shared" else 1, "bins": args.bins,
        "directions": args.directions, "resolution": args.resolution,
        "max_impulse": args.max_impulse, "chunk": args.chunk,
        "wall_time_s": round(wall, 2), "compile_s": round(result.compile_s, 2),
        "run_s": round(result.run_s, 2), "env_steps": result.env_steps,
        "physics_steps": result.physics_steps,
        "env_steps_per_s": round(result.env_steps / result.run_s, 1),
        "physics_steps_per_s": round(result.physics_steps / result.run_s, 1),
        "train_episodes": result.train_episodes,
        "nonfinite_episodes": result.nonfinite, "floor_contact_episodes": result.floor_contact,
        "survived_above_first_failure": {c: above[c].tolist() for c in above},
        "versions": versions(),
    }
    output.write_csv(os.path.join(args.out, "sweep.csv"), rows)
    output.write_json(os.path.join(args.out, "sweep.json"),
                      {"robot": args.robot, "rows": rows, "meta": meta})
    output.write_polar(os.path.join(args.out, "polar.png"), args.robot,
                       result.directions_deg,
                       {c: ranges[c] for c in ars_sweep.CONTROLLERS}, ars_sweep.LABELS)

    print(f"{'direction':>9}  {'baseline':>9}  {'ars':>9}  {'ratio':>6}  {'LIP bound':>9}"
          "   (N·s; paper: ratio 1.01-1.14)")
    for r in rows:
        ratio = f"{r['ratio']:.3f}" if r["ratio"] is not None else "-"
        print(f"{r['direction_deg']:>8.0f}°  {r['baseline_impulse']:>9.1f}  "
              f"{r['ars_impulse']:>9.1f}  {ratio:>6}  {r['capture_point_bound']:>9.1f}")
    print(f"wall {wall:.1f} s (compile {result.compile_s:.1f} s), {result.env_steps} env steps "
          f"({result.physics_steps} physics steps), "
          f"{meta['physics_steps_per_s']:.0f} physics steps/s; "
          f"non-finite episodes {result.nonfinite}; wrote {args.out}/sweep.csv, sweep.json, polar.png")
    return 0
