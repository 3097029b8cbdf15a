"""The clip job: the sweep's cell replayed, checked against what the sweep found, drawn
and written."""
from __future__ import annotations

import argparse
import os

import mujoco

from mjxbal import command
from mjxbal.render import episode, frames, video
from mjxbal.render.gl import GL_HINT


def _names(sweep: episode.Sweep, asked: str) -> tuple[str, str]:
    names = tuple(x.strip() for x in asked.split(",") if x.strip()) or sweep.spec.controllers[:2]
    unknown = [n for n in names if n not in sweep.spec.controllers]
    if len(names) != 2 or unknown:
        raise command.Refused(f"--controllers must name two of {', '.join(sweep.spec.controllers)}")
    return names


def make_clip(args: argparse.Namespace, log: command.Log) -> str:
    """Replay, draw and write the clip the flags ask for; returns what is printed."""
    sweep = episode.load(args.robot, args.sweep)
    names = _names(sweep, args.controllers)
    count = max(episode.learners(sweep, n) for n in names)
    if args.learner is not None and args.learner > count:
        raise command.Refused(f"--learner {args.learner}: the sweep trained {count}")
    learner = (args.learner - 1 if args.learner is not None
               else episode.first_differing(sweep, names, args.direction, args.impulse, count))
    row, impulse = episode.cell(sweep, args.direction, args.impulse, names, learner)
    direction = float(args.direction) % 360.0
    out = args.out or os.path.join(os.path.dirname(args.sweep),
                                   f"push_{direction:g}deg_{impulse:g}Ns.mp4")
    log(f"replaying {args.robot}, {impulse:g} N·s toward {direction:g}°: {' vs '.join(names)} "
        "(compiling the sweep's cell ...)")
    episodes = episode.replay(sweep, row, names, learner)
    for name, ep in zip(names, episodes, strict=True):
        recorded = bool(episode.survived(sweep, name, learner).ravel()[row])
        if recorded == ep.failed:
            log(f"note: {name} {'fell' if ep.failed else 'survived'} in this replay but "
                f"{'survived' if recorded else 'fell'} in the sweep (a marginal push: the "
                "two programs differ in float round-off)")
    title = f"{args.robot}: a push of {impulse:g} N·s toward {direction:g}° (0° = forward)"
    log(f"drawing {'up to ' + str(args.frames) + ' frames' if args.frames else 'the clip'} "
        f"at {args.fps:g} fps ...")
    try:
        shots = frames.clip(sweep.spec.mj_model, episodes, direction, title, args.fps,
                            args.size, args.frames)
    except mujoco.FatalError as e:   # the GL context went away since the probe
        raise command.Refused(f"cannot draw ({str(e)[:120]}); {GL_HINT}") from None
    video.write(out, shots, args.fps)
    ends = "; ".join(f"{ep.label}: " + (f"fell at t = {ep.end_time:.2f} s" if ep.failed
                                        else "survived") for ep in episodes)
    return f"{ends}\nwrote {out} ({len(shots)} frames, {len(shots) / args.fps:.1f} s)"
