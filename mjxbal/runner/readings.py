"""The readings axis: one study run under several readings of its paper side by side,
and a readings x claims table of what each gives.

A `Reading` is a name, the settings it changes from the study's defaults and a note (the
sentence of the paper it reads, or the open choice it takes). A `Claim` is one of the
paper's results: what the paper says, how a reading's result measures it and whether
the measure holds it. `run` hands the readings to the study in groups: readings that
differ only in fields the study can vmap over (its `traced` fields, e.g. an exploration
rate held as an array) form one group and are run by one call, one compiled program;
readings whose changes alter shapes or programs run one group each, in turn, each
under its own checkpoint scope (`Runner.scope`, named after the group's first reading),
so a killed study resumes every reading where it stopped. `write` then gives
`readings.csv`, `readings.json` and a Markdown table for the paper's page. Nothing here
knows a robot."""
from __future__ import annotations

import dataclasses
import os
from collections.abc import Callable, Mapping, Sequence
from typing import Any

from mjxbal.files import write_csv, write_json, write_text
from mjxbal.runner.pieces import Runner


@dataclasses.dataclass(frozen=True)
class Reading:
    """A reading of the paper: the study's settings with `overrides` applied."""

    name: str
    overrides: Mapping[str, Any] = dataclasses.field(default_factory=dict)
    note: str = ""


@dataclasses.dataclass(frozen=True)
class Claim:
    """One claim of the paper: `paper` says what it reports; `measure(result)` is a
    reading's figure for it (JSON-able); `holds(figure)` whether that figure meets it
    (None where it cannot be decided)."""

    name: str
    paper: str
    measure: Callable[[Any], Any]
    holds: Callable[[Any], bool | None]


GroupRun = Callable[[Any, Sequence[Reading], Runner], Sequence[Any]]


def settings_for(settings: Any, reading: Reading) -> Any:
    """`settings` with the reading's overrides; ValueError naming an unknown field."""
    fields = {f.name for f in dataclasses.fields(settings)}
    unknown = sorted(set(reading.overrides) - fields)
    if unknown:
        raise ValueError(f"reading {reading.name!r} changes {', '.join(unknown)}, which the "
                         f"settings do not have")
    return dataclasses.replace(settings, **reading.overrides)


def groups(readings: Sequence[Reading], traced: frozenset[str] = frozenset()
           ) -> list[list[Reading]]:
    """The readings in groups that differ only in `traced` fields, in first-seen order."""
    names = [r.name for r in readings]
    if len(set(names)) != len(names) or not names:
        raise ValueError(f"readings need distinct names, got {names}")
    found: dict[tuple, list[Reading]] = {}
    for r in readings:
        static = tuple(sorted((k, repr(v)) for k, v in r.overrides.items() if k not in traced))
        found.setdefault(static, []).append(r)
    return list(found.values())


def run(readings: Sequence[Reading], settings: Any, runner: Runner, run_group: GroupRun,
        traced: frozenset[str] = frozenset()) -> dict[str, Any]:
    """Each reading's result, by name. `run_group(settings, group, runner)` runs one
    group (its settings are the first reading's; the others differ only in `traced`
    fields, which it reads from `settings_for(settings, reading)`) and returns one result
    per reading, in order."""
    out: dict[str, Any] = {}
    parts = groups(readings, traced)
    for i, group in enumerate(parts):
        runner.log(f"readings: {', '.join(r.name for r in group)} ({i + 1} of {len(parts)})")
        # scoped by its first reading's name, which stays put if readings are added
        with runner.scope(group[0].name):
            results = run_group(settings_for(settings, group[0]), group, runner)
        if len(results) != len(group):
            raise ValueError(f"a group of {len(group)} readings gave {len(results)} results")
        out.update({r.name: res for r, res in zip(group, results, strict=True)})
    return out


def table(readings: Sequence[Reading], claims: Sequence[Claim],
          results: Mapping[str, Any]) -> list[dict[str, Any]]:
    """One row per reading x claim: the paper's words, the reading's figure, whether it
    holds."""
    rows = []
    for r in readings:
        for c in claims:
            figure = c.measure(results[r.name])
            rows.append({"reading": r.name, "claim": c.name, "paper": c.paper,
                         "measured": figure, "holds": c.holds(figure), "note": r.note})
    return rows


def _cell(figure: Any, holds: bool | None) -> str:
    mark = {True: "yes", False: "no", None: "-"}[holds]
    shown = f"{figure:.3g}" if isinstance(figure, float) else str(figure)
    return f"{shown} ({mark})"


def markdown(readings: Sequence[Reading], claims: Sequence[Claim],
             rows: Sequence[Mapping[str, Any]]) -> str:
    """The readings x claims table in Markdown: a row per reading, a column per claim,
    each cell the figure and whether it holds; the paper's figures in the header row."""
    by = {(r["reading"], r["claim"]): r for r in rows}
    head = "| reading | " + " | ".join(f"{c.name} (paper: {c.paper})" for c in claims) + " |"
    lines = [head, "|" + "---|" * (len(claims) + 1)]
    for r in readings:
        cells = [_cell(by[r.name, c.name]["measured"], by[r.name, c.name]["holds"]) for c in claims]
        lines.append(f"| {r.name} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def write(out_dir: str, readings: Sequence[Reading], claims: Sequence[Claim],
          results: Mapping[str, Any], stem: str = "readings") -> list[dict[str, Any]]:
    """`<stem>.csv`, `<stem>.json` (with each reading's overrides and note) and
    `<stem>.md` under `out_dir`; returns the table's rows."""
    rows = table(readings, claims, results)
    write_csv(os.path.join(out_dir, f"{stem}.csv"), rows)
    write_json(os.path.join(out_dir, f"{stem}.json"), {
        "readings": [{"name": r.name, "overrides": dict(r.overrides), "note": r.note}
                     for r in readings],
        "claims": [{"name": c.name, "paper": c.paper} for c in claims], "rows": rows})
    write_text(os.path.join(out_dir, f"{stem}.md"), markdown(readings, claims, rows))
    return rows
