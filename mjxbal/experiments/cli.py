"""`python -m mjxbal.experiments ROBOT`: the figures and numbers of a robot's paper. The
flags after ROBOT are that robot's study settings (`ROBOT --help` lists them)."""
from __future__ import annotations

import argparse
import dataclasses
import os
import sys
import time
from collections.abc import Sequence
from typing import Any

from mjxbal import command, robots

PROG = "python -m mjxbal.experiments"


def overview() -> argparse.ArgumentParser:
    """The help shown without a robot: which robots have experiments, and how to get
    one robot's own flags."""
    p = command.OneLineParser(prog=PROG, description="Reproduce a paper's figures (PNG) and "
                              "numbers (CSV/JSON). Each robot has its own settings: "
                              f"`{PROG} ROBOT --help` lists them.")
    p.add_argument("robot", choices=robots.with_job("study_settings"),
                   help="whose paper to reproduce")
    return p


def _robot(argv: Sequence[str] | None) -> str:
    pre = argparse.ArgumentParser(add_help=False)
    pre.add_argument("robot", nargs="?", default=None)
    name = pre.parse_known_args(argv)[0].robot
    known = robots.with_job("study_settings")
    if name is None or name.startswith("-"):
        raise command.UsageError(f"name a robot: one of {', '.join(known)}")
    if name not in known:
        raise command.UsageError(f"no experiments for robot {name!r}; known: {', '.join(known)}")
    return name


def parser(robot: str) -> argparse.ArgumentParser:
    p = command.OneLineParser(prog=PROG, description="Reproduce a paper's figures (PNG) "
                              "and numbers (CSV/JSON).")
    p.add_argument("robot", help=f"one of: {', '.join(robots.with_job('study_settings'))}")
    p.add_argument("--out", default=None, help="output folder (default results/experiments/ROBOT)")
    command.add_console_flags(p)
    command.add_cluster_flags(p)
    p.add_argument("--resume", action="store_true",
                   help="continue an interrupted study from the checkpoint in --out")
    command.add_settings_flags(p, robots.get(robot).study_settings)
    return p


def checked(argv: Sequence[str] | None) -> tuple[str, argparse.Namespace, Any]:
    """(robot, parsed flags, resolved settings); UsageError on bad input."""
    command.check_stack()
    robot = _robot(argv)
    args, settings = command.parse_settings(parser(robot), argv,
                                            robots.get(robot).study_settings,
                                            os.path.join("results", "experiments", robot))
    command.cluster_from(args)
    return robot, args, settings


def run_study(robot: str, settings: Any, args: argparse.Namespace, log: command.Log) -> str:
    """The robot's study through the runner (checkpointed), then its report."""
    from mjxbal import cluster, exported
    from mjxbal.runner.checkpoint import Checkpoint
    from mjxbal.runner.pieces import Runner

    t0 = time.perf_counter()
    stamp = dataclasses.asdict(settings) | {"robot": robot, "job": "experiments"}
    versions = command.versions()
    checkpoint = Checkpoint(os.path.join(args.out, ".checkpoint"), stamp, versions, args.resume)
    store = exported.for_job(stamp | {"versions": versions})
    result = robots.part(robot, "study").run(settings, Runner(checkpoint, log, store))
    wall = time.perf_counter() - t0
    if not cluster.is_writer():
        return f"this process: done; process 0 wrote {args.out}/"
    report = robots.part(robot, "report")
    payload = report.write(result, args.out, {"wall": round(wall, 1)})
    checkpoint.remove()
    return f"{report.summary(payload)}\nwall {wall:.1f} s; wrote {args.out}/ (JSON, CSVs, PNGs)"


def main(argv: Sequence[str] | None = None) -> int:
    words = list(sys.argv[1:] if argv is None else argv)
    if words and words[0] in ("-h", "--help"):
        overview().print_help()
        return 0
    try:
        robot, args, settings = checked(argv)
    except command.UsageError as e:
        return command.fail(PROG, str(e))
    return command.run_job(PROG, settings.devices, lambda n_dev, log: run_study(
        robot, dataclasses.replace(settings, devices=n_dev), args, log), args, args.out)
