"""`python -m mjxbal.render --robot NAME --direction DEG [--impulse J] --out clip.mp4`: one
push of a finished sweep (`--from`, default results/<robot>/sweep.json) replayed by the
sweep's own compiled code, two controllers side by side, written as MP4 or GIF."""
from __future__ import annotations

import argparse
import os
from typing import Sequence

from mjxbal import command, robots, settings
from mjxbal.render.gl import gl_problem

PROG = "python -m mjxbal.render"



def parser() -> argparse.ArgumentParser:
    p = command.OneLineParser(prog=PROG, description="A clip of one push: two controllers "
                              "side by side, the push drawn as an arrow.")
    p.add_argument("--robot", default="ars",
                   help=f"one of: {', '.join(robots.with_job('sweep_settings'))} (default ars)")
    command.add_number(p, "--direction", float, None, "push direction, degrees",
                       minimum=-360.0, maximum=360.0, required=True)
    command.add_number(p, "--impulse", float, None, "N·s, on the sweep's grid (default: the "
                       "largest impulse one controller survives and the other does not)",
                       positive=True, maximum=settings.IMPULSE_MAX)
    p.add_argument("--from", dest="sweep", default=None,
                   help="the sweep.json whose controllers to show (default results/<robot>/)")
    p.add_argument("--controllers", default="",
                   help="two of the sweep's controllers, comma-separated (default its first two)")
    command.add_number(p, "--learner", int, None, "which learner of a controller trained "
                       "over seeds (default: the first whose outcomes differ from the other "
                       "controller's there)", minimum=1, maximum=settings.RUNS_MAX)
    p.add_argument("--out", default=None,
                   help="the clip, .mp4 or .gif (default results/<robot>/push_<dir>_<J>.mp4)")
    command.add_number(p, "--fps", float, 25.0, "frames per second", positive=True,
                       maximum=240.0)
    command.add_number(p, "--frames", int, 0, "at most this many frames (0: all)", minimum=0,
                       maximum=100_000)
    p.add_argument("--size", default="400x320", help="one panel's WIDTHxHEIGHT in px")
    command.add_console_flags(p)
    return p


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(x) for x in text.lower().split("x"))
    except ValueError:
        raise command.UsageError(f"--size {text!r}: expected WIDTHxHEIGHT, e.g. 400x320") from None
    if not (16 <= w <= 4096 and 16 <= h <= 4096):
        raise command.UsageError(f"--size {text!r}: each side must be 16 to 4096 px")
    return w, h


def checked(argv: Sequence[str] | None) -> argparse.Namespace:
    """The parsed flags, every one checked before MuJoCo or JAX is imported."""
    command.check_stack()
    args = parser().parse_args(argv)
    if args.robot not in robots.names():
        raise command.UsageError(robots.unknown(args.robot))
    info = robots.get(args.robot)
    if info.sweep_settings is None:
        raise command.UsageError(info.no_sweep or f"robot {args.robot!r} has no push sweep")
    args.size = _size(args.size)
    args.sweep = args.sweep or os.path.join("results", args.robot, "sweep.json")
    if not os.path.isfile(args.sweep):
        raise command.UsageError(f"no sweep at {args.sweep}: run `python -m mjxbal.sweep "
                                 f"--robot {args.robot}` first, or pass --from")
    if args.out is not None:
        from mjxbal.render.video import FORMATS

        if os.path.splitext(args.out)[1].lower() not in FORMATS:
            raise command.UsageError(f"--out {args.out!r}: the clip must end in .mp4 or .gif")
        command.check_writable(os.path.dirname(os.path.abspath(args.out)))
    return args


def main(argv: Sequence[str] | None = None) -> int:
    try:
        args = checked(argv)
    except command.UsageError as e:
        return command.fail(PROG, str(e))
    problem = gl_problem()
    if problem:
        return command.fail(PROG, problem)

    def job(n_dev: int, log: command.Log) -> str:
        from mjxbal.render.make import make_clip  # after the checks: this imports JAX

        return make_clip(args, log)

    return command.run_job(PROG, 0, job, args)
