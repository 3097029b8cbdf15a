"""The robot registry: each robot is a package (`mjxbal.robots.<name>` for the robots
shipped here) listed once in `REGISTRY`, whose `__init__` (JAX-free) holds its
`RobotInfo`, and whose modules the command lines load by name when they need them:

- `sweep.py`: `make_spec(settings) -> runner.sweep.SweepSpec` (for `python -m mjxbal.sweep`);
- `study.py`: `run(settings, runner) -> result` and `report.py`: `write(result, out_dir,
  timings) -> payload`, `summary(payload) -> str` (for `python -m mjxbal.experiments`);
- `bench.py`: `training_loop(batch, n_control, chunk, devices) -> (fn(key), env)` (for
  `python -m mjxbal.bench`).

Importing this package, or a robot's `RobotInfo`, does not import JAX. Code of your own
can add a robot of its own package with `REGISTRY["name"] = "my_package.my_robot"`
(CONTRIBUTING.md walks through one)."""
from __future__ import annotations

import dataclasses
import importlib
from types import ModuleType

REGISTRY: dict[str, str] = {
    "ars": "mjxbal.robots.ars",
    "nao": "mjxbal.robots.nao",
    "arm": "mjxbal.robots.arm",
    "darwin": "mjxbal.robots.darwin",
    "hoap2": "mjxbal.robots.hoap2",
}


@dataclasses.dataclass(frozen=True)
class RobotInfo:
    """What the command lines know of a robot before importing JAX: its settings
    classes (None where the robot has no such job)."""

    name: str
    summary: str
    sweep_settings: type | None = None
    study_settings: type | None = None
    has_bench: bool = False
    no_sweep: str = ""        # why the robot has no push sweep, and what to run instead


def names() -> tuple[str, ...]:
    return tuple(REGISTRY)


def unknown(name: str) -> str:
    return f"unknown robot {name!r}; known: {', '.join(REGISTRY)}"


def _package(name: str) -> str:
    if name not in REGISTRY:
        raise ValueError(unknown(name))
    return REGISTRY[name]


def get(name: str) -> RobotInfo:
    """The `RobotInfo` of robot `name`; ValueError for an unknown one."""
    return importlib.import_module(_package(name)).ROBOT


def part(name: str, module: str) -> ModuleType:
    """Module `module` (e.g. "sweep") of robot `name`'s package."""
    return importlib.import_module(f"{_package(name)}.{module}")


def with_job(job: str) -> tuple[str, ...]:
    """The robots that have `job` ("sweep_settings", "study_settings" or "has_bench")."""
    return tuple(n for n in REGISTRY if getattr(get(n), job))
