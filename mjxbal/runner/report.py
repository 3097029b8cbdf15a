"""A sweep's outputs, built from the columns its robot declares: the printed table,
`sweep.csv`, `sweep.json` (rows + meta) and the figures (`figures`), each written
atomically."""
from __future__ import annotations

import dataclasses
import os
from typing import Any

import numpy as np

from mjxbal.files import write_csv, write_json
from mjxbal.runner import figures, saved
from mjxbal.runner.sweep import Column, SweepResult, SweepSpec


def rows(result: SweepResult, columns: list[Column]) -> list[dict[str, Any]]:
    """One row per direction: `direction_deg`, then every column."""
    return [{"direction_deg": float(deg)} | {c.name: c.values[i] for c in columns}
            for i, deg in enumerate(result.directions_deg)]


def episode_counts(result: SweepResult, spec: SweepSpec) -> dict[str, dict[str, int]]:
    """Per kind of ending (`nonfinite`, then the env's declared metrics), the episodes
    of each controller that ended that way."""
    kinds = {"nonfinite_episodes": lambda t: t.nonfinite}
    kinds |= {f"{m}_episodes": (lambda t, m=m: t.metrics[m]) for m in spec.metric_names}
    return {kind: {c: int((np.asarray(get(result.outcomes[c])) > 0).sum())
                   for c in spec.controllers}
            for kind, get in kinds.items()}


def meta(result: SweepResult, spec: SweepSpec, settings: Any, wall_s: float,
         counts: dict[str, dict[str, int]], versions: dict[str, str]) -> dict[str, Any]:
    """The settings, timing, step counts and rates, episode counts, versions, and the
    robot's own entries."""
    env_steps, physics_steps = spec.steps(result)
    run_s = max(result.run_s, 1e-9)
    return (dataclasses.asdict(settings) | {
        "wall_time_s": round(wall_s, 2), "compile_s": round(result.compile_s, 2),
        "compile_s_by_program": result.programs,
        "run_s": round(result.run_s, 2), "env_steps": env_steps,
        "physics_steps": physics_steps,
        "env_steps_per_s": round(env_steps / run_s, 1),
        "physics_steps_per_s": round(physics_steps / run_s, 1)}
        | counts | spec.meta(result) | {"versions": versions})


def table(result: SweepResult, columns: list[Column], note: str) -> str:
    """The table as printed: a row per direction, the columns that have a title."""
    shown = [c for c in columns if c.title]
    width = [max(len(c.title), 7) for c in shown]
    lines = ["direction  " + "  ".join(f"{c.title:>{w}}" for c, w in zip(shown, width,
                                                                         strict=True))
             + f"   {note}"]
    for i, deg in enumerate(result.directions_deg):
        cells = ["-" if c.values[i] is None else format(c.values[i], c.fmt) for c in shown]
        lines.append(f"{deg:>8.0f}°  " + "  ".join(f"{x:>{w}}" for x, w in zip(cells, width,
                                                                                strict=True)))
    return "\n".join(lines)


def write(out_dir: str, robot: str, result: SweepResult, columns: list[Column],
          meta_: dict[str, Any], labels: dict[str, str] | None = None) -> list[str]:
    """sweep.csv, sweep.json, the figures (`figures.write_all`) and sweep.npz (for
    clips) under `out_dir`; returns the names written."""
    table_rows = rows(result, columns)
    write_csv(os.path.join(out_dir, "sweep.csv"), table_rows)
    write_json(os.path.join(out_dir, "sweep.json"),
               {"robot": robot, "rows": table_rows, "meta": meta_})
    drawn = figures.write_all(out_dir, robot, result, columns, labels or {})
    saved.save(os.path.join(out_dir, "sweep.npz"), result)
    return ["sweep.csv", "sweep.json", *drawn, "sweep.npz"]
