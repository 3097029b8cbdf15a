"""`python -m mjxbal.experiments ROBOT`: the figures and numbers of a robot's paper."""
from __future__ import annotations

import os
import sys
import time
from collections.abc import Sequence

from mjxbal.sweep.cli import OneLineParser

EXPERIMENTS = ("nao",)
PARTS = ("paper", "soles", "variants")


def parser() -> OneLineParser:
    p = OneLineParser(prog="python -m mjxbal.experiments",
                      description="Reproduce a paper's figures (PNG) and numbers (CSV/JSON).")
    p.add_argument("robot", help=f"one of: {', '.join(EXPERIMENTS)}")
    p.add_argument("--seeds", type=int, default=32, help="DQN runs per setting (default 32)")
    p.add_argument("--episodes", type=int, default=100, help="training episodes per run")
    p.add_argument("--max-steps", type=int, default=6000, help="control-step budget per run")
    p.add_argument("--parts", default=",".join(PARTS),
                   help=f"comma-separated subset of {','.join(PARTS)}")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--devices", type=int, default=0,
                   help="JAX devices to spread the runs over (default 0: all; on a CPU, one per core)")
    p.add_argument("--out", default=None, help="output folder (default results/experiments/ROBOT)")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    p = parser()
    args = p.parse_args(argv)
    parts = tuple(x for x in args.parts.split(",") if x)
    problems = []
    if args.robot not in EXPERIMENTS:
        problems.append(f"no experiments for robot {args.robot!r}; known: {', '.join(EXPERIMENTS)}")
    for name in ("seeds", "episodes", "max_steps"):
        if getattr(args, name) < 1:
            problems.append(f"--{name.replace('_', '-')} must be a positive integer")
    if args.devices < 0:
        problems.append(f"--devices must be 0 (all) or positive, got {args.devices}")
    if not parts or any(x not in PARTS for x in parts):
        problems.append(f"--parts must be a comma-separated subset of {','.join(PARTS)}")
    out = args.out or os.path.join("results", "experiments", args.robot)
    try:
        os.makedirs(out, exist_ok=True)
    except OSError as e:
        problems.append(f"cannot write to --out {out!r}: {e.strerror or e}")
    if problems:
        print(f"{p.prog}: error: {problems[0]}", file=sys.stderr)
        return 2

    from mjxbal import compile_cache, devices
    from mjxbal.experiments import nao_report, nao_study

    try:  # one CPU device per core: each runs its share of the runs on its own core
        n_dev = devices.start(args.devices)
    except ValueError as e:
        print(f"{p.prog}: error: --devices: {e}", file=sys.stderr)
        return 2
    compile_cache.enable()
    t0 = time.perf_counter()

    def log(msg: str) -> None:
        print(f"[{time.perf_counter() - t0:6.1f} s] {msg}", file=sys.stderr, flush=True)

    settings = nao_study.StudySettings(seeds=args.seeds, episodes=args.episodes,
                                       max_steps=args.max_steps, seed=args.seed, parts=parts,
                                       devices=n_dev)
    result = nao_study.run(settings, log)
    wall = time.perf_counter() - t0
    payload = nao_report.write(result, out, {"wall": round(wall, 1)})
    for section in ("adhoc", "dqn", "snapshots", "soles", "variants"):
        if section in payload:
            print(f"== {section}")
            for name, row in payload[section].items():
                print(f"  {name}: {row}")
    print(f"wall {wall:.1f} s; wrote {out}/nao_study.json, CSVs and PNGs")
    return 0
