"""`python -m mjxbal.sweep --robot NAME`: the impulse-range sweep of one robot, written
as sweep.csv, sweep.json and polar.png under --out, with the table printed. The flags
after --robot are that robot's sweep settings (`--robot NAME --help` lists them)."""
from __future__ import annotations

import argparse
import os
from typing import Any, Sequence

from mjxbal import command, robots

PROG = "python -m mjxbal.sweep"
DEFAULT_ROBOT = "ars"


def parser(robot: str) -> argparse.ArgumentParser:
    """The flags of `robot`'s sweep: --robot, --out, --resume and its settings."""
    p = command.OneLineParser(
        prog=PROG, description="Largest push impulse survived per direction, per controller.")
    p.add_argument("--robot", default=DEFAULT_ROBOT,
                   help=f"one of: {', '.join(robots.with_job('sweep_settings'))}")
    p.add_argument("--out", default=None, help="output folder (default results/<robot>/)")
    command.add_console_flags(p)
    command.add_cluster_flags(p)
    p.add_argument("--resume", action="store_true",
                   help="continue an interrupted sweep from the checkpoint in --out")
    command.add_settings_flags(p, robots.get(robot).sweep_settings)
    return p


def _robot(argv: Sequence[str] | None) -> str:
    """The --robot value, read before the robot's own flags are known."""
    pre = argparse.ArgumentParser(add_help=False)
    pre.add_argument("--robot", default=DEFAULT_ROBOT)
    name = pre.parse_known_args(argv)[0].robot
    if name not in robots.names():
        raise command.UsageError(robots.unknown(name))
    info = robots.get(name)
    if info.sweep_settings is None:
        raise command.UsageError(info.no_sweep or f"robot {name!r} has no sweep yet")
    return name


def checked(argv: Sequence[str] | None) -> tuple[str, argparse.Namespace, Any]:
    """(robot, parsed flags, resolved settings); UsageError on bad input."""
    command.check_stack()
    robot = _robot(argv)
    args, settings = command.parse_settings(parser(robot), argv,
                                            robots.get(robot).sweep_settings,
                                            os.path.join("results", robot))
    command.cluster_from(args)
    return robot, args, settings


def main(argv: Sequence[str] | None = None) -> int:
    try:
        robot, args, settings = checked(argv)
    except command.UsageError as e:
        return command.fail(PROG, str(e))

    def job(n_dev: int, log: command.Log) -> str:
        from mjxbal.sweep.job import run_sweep  # after the checks: this imports JAX

        log(f"{robot} sweep on {n_dev} device(s)")
        return run_sweep(robot, settings, args.out, args.resume, log)

    return command.run_job(PROG, settings.devices, job, args, args.out)
