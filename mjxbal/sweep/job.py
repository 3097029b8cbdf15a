"""The sweep job behind the command line: the robot's spec from the registry, the
generic runner with its checkpoint, the report. Returns what the command prints."""
from __future__ import annotations

import dataclasses
import os
import time
from typing import Any

import jax

from mjxbal import cluster, command, exported, robots
from mjxbal.runner import report, sweep
from mjxbal.runner.checkpoint import Checkpoint
from mjxbal.runner.pieces import Runner


def run_sweep(robot: str, settings: Any, out_dir: str, resume: bool, log: command.Log) -> str:
    """Run `robot`'s sweep with `settings`, write its outputs under `out_dir`; returns the
    printed table and summary. CheckpointError when `resume` cannot be honoured."""
    t0 = time.perf_counter()
    spec = robots.part(robot, "sweep").make_spec(settings)
    versions = command.versions()
    stamp = dataclasses.asdict(settings) | {"robot": robot}
    checkpoint = Checkpoint(os.path.join(out_dir, ".checkpoint"), stamp, versions, resume)
    store = exported.for_job(stamp | {"versions": versions})
    result = sweep.run(spec, settings, Runner(checkpoint, log, store))
    wall = time.perf_counter() - t0
    columns = spec.columns(result)
    counts = report.episode_counts(result, spec)
    meta = report.meta(result, spec, settings, wall, counts, versions)
    if not cluster.is_writer():
        return f"process {jax.process_index()}: done; process 0 wrote {out_dir}"
    written = report.write(out_dir, robot, result, columns,
                           meta | {"processes": jax.process_count()}, spec.labels)
    checkpoint.remove()
    return (report.table(result, columns, spec.note) + "\n"
            f"wall {wall:.1f} s (compile {result.compile_s:.1f} s), {meta['env_steps']} env "
            f"steps ({meta['physics_steps']} physics steps), "
            f"{meta['physics_steps_per_s']:.0f} physics steps/s; non-finite episodes "
            f"{counts['nonfinite_episodes']}; wrote {out_dir}/: {', '.join(written)}")
