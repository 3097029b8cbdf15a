"""What is done with each robot: a package per robot (`mjxbal.robots.<name>` for the
robots shipped here), named by the one registry (`mjxbal.registry.ROBOTS[name].package`),
whose `__init__` (JAX-free) holds its `RobotInfo`, and whose modules the command lines
load by name when they need them:

- `sweep.py`: `make_spec(settings) -> runner.sweep.SweepSpec` (for `python -m mjxbal.sweep`);
- `study.py`: `run(settings, runner) -> result` and `report.py`: `write(result, out_dir,
  timings) -> payload`, `summary(payload) -> str` (for `python -m mjxbal.experiments`);
- `bench.py`: `training_loop(batch, n_control, chunk, devices) -> (fn(key), env)` and
  `replayed(env, key, n_control, record) -> frames` (the states native MuJoCo replays),
  for `python -m mjxbal.bench` (`robots.episode_bench` builds both from one episode).

Importing this package, or a robot's `RobotInfo`, does not import JAX. Code of your own
adds a robot of its own package with `mjxbal.registry.register(Robot(...))`
(CONTRIBUTING.md walks through one)."""
from __future__ import annotations

import dataclasses
import importlib
from types import ModuleType

from mjxbal import registry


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
    return tuple(registry.ROBOTS)


def unknown(name: str) -> str:
    return f"unknown robot {name!r}; known: {', '.join(registry.ROBOTS)}"


def _package(name: str) -> str:
    if name not in registry.ROBOTS:
        raise ValueError(unknown(name))
    return registry.ROBOTS[name].package


def get(name: str) -> RobotInfo:
    """The `RobotInfo` of robot `name`; ValueError for an unknown one."""
    return importlib.import_module(_package(name)).ROBOT


def part(name: str, module: str) -> ModuleType:
    """Module `module` (e.g. "sweep") of robot `name`'s package."""
    return importlib.import_module(f"{_package(name)}.{module}")


def with_job(job: str) -> tuple[str, ...]:
    """The robots that have `job` ("sweep_settings", "study_settings" or "has_bench")."""
    return tuple(n for n in registry.ROBOTS if getattr(get(n), job))
