"""The one registry: every robot once, with its envs and the package of what is done with
it (its sweep, study, report and bench).

- `make(name, **config)` builds any registered env (`mjxbal.make` is the same), keyword
  arguments overriding its config's fields: `make("ars", episode_time=3.0)`.
- `ROBOTS[name].package` is the robot's package under `mjxbal.robots` (or one of your
  own), whose JAX-free `__init__` holds its `RobotInfo`; the command lines load its
  modules by name (`mjxbal.robots.get`, `part`).

Code of your own adds a robot with `register(Robot(...))` (CONTRIBUTING.md walks through
one). Nothing here imports JAX: an env's module is imported when it is made."""
from __future__ import annotations

import dataclasses
import importlib
from typing import Any


@dataclasses.dataclass(frozen=True)
class Robot:
    """A robot: its envs (name -> "module:EnvClass"; the first is its main env, named
    like the robot) and the package of what is done with it."""

    name: str
    envs: dict[str, str]
    package: str


ROBOTS: dict[str, Robot] = {}


def register(robot: Robot) -> Robot:
    """Add `robot` (replacing one of the same name); ValueError if one of its env names
    belongs to another robot."""
    for env in robot.envs:
        owner = env_owner(env)
        if owner is not None and owner != robot.name:
            raise ValueError(f"env {env!r} is robot {owner!r}'s")
    ROBOTS[robot.name] = robot
    return robot


def env_owner(env: str) -> str | None:
    """The robot whose env `env` is, or None."""
    return next((r.name for r in ROBOTS.values() if env in r.envs), None)


def env_names() -> tuple[str, ...]:
    """Every registered env, robot by robot."""
    return tuple(e for r in ROBOTS.values() for e in r.envs)


def env_class(name: str) -> type:
    """The class of env `name`; ValueError naming the known envs if there is none."""
    owner = env_owner(name)
    if owner is None:
        raise ValueError(f"unknown env {name!r}; known: {', '.join(env_names())}")
    module, _, cls = ROBOTS[owner].envs[name].partition(":")
    return getattr(importlib.import_module(module), cls)


def make(name: str, **config: Any) -> Any:
    """Env `name` with its config's fields overridden by `config` (ValueError for a
    field its config does not have)."""
    cls = env_class(name)
    fields = {f.name for f in dataclasses.fields(cls.config_type)}
    unknown = sorted(set(config) - fields)
    if unknown:
        raise ValueError(f"{name}: no setting {', '.join(map(repr, unknown))}; its settings: "
                         f"{', '.join(sorted(fields))}")
    return cls(dataclasses.replace(cls.config_type(), **config))


for _robot in (
    Robot("ars", {"ars": "mjxbal.envs.ars.env:ArsEnv"}, "mjxbal.robots.ars"),
    Robot("nao", {"nao": "mjxbal.envs.nao.env:NaoEnv"}, "mjxbal.robots.nao"),
    Robot("arm", {"arm": "mjxbal.envs.arm.hammer:ArmEnv",
                  "arm_whiteboard": "mjxbal.envs.arm.whiteboard:WhiteboardEnv"},
          "mjxbal.robots.arm"),
    Robot("darwin", {"darwin": "mjxbal.envs.darwin.env:DarwinEnv"}, "mjxbal.robots.darwin"),
    Robot("hoap2", {"hoap2": "mjxbal.envs.hoap2.env:Hoap2Stand",
                    "hoap2_teach": "mjxbal.envs.hoap2.env:Hoap2Teach",
                    "hoap2_reproduce": "mjxbal.envs.hoap2.env:Hoap2Reproduce"},
          "mjxbal.robots.hoap2"),
):
    register(_robot)
