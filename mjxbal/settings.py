"""Settings of a run as frozen dataclasses whose fields declare their own checks, so
that a command line can build its flags from them and refuse bad input in a fraction
of a second, before JAX is imported. Nothing here imports JAX.

A field made with `flag(default, help, minimum=..., choices=...)` is a command-line
flag; `problems(settings)` lists what is wrong with a value, one line each."""
from __future__ import annotations

import dataclasses
import math
import os
from typing import Any

from mjxbal import devices

MEMORY_SHARE = 0.5  # of the host's memory a run may plan to hold at once
SEED_MAX = 2**32 - 1   # a seed is a uint32 PRNG seed
DEVICES_MAX = 4096
RUNS_MAX = 4096        # learners, seeds or runs trained side by side
EPISODES_MAX = 1_000_000
IMPULSE_MAX = 10_000.0  # N·s


def flag(default: Any, help: str, minimum: float | None = None,
         choices: tuple[str, ...] | None = None, positive: bool = False,
         maximum: float | None = None) -> Any:
    """A settings field that is also a command-line flag. `minimum` and `maximum` are
    inclusive; `positive` asks for a value > 0; `choices` (for a tuple field: each item)
    limits the values. A numeric flag must be finite and must declare a `maximum`, so
    that no number, however large, reaches the job unchecked."""
    if isinstance(default, (int, float)) and not isinstance(default, bool) and maximum is None:
        raise TypeError(f"a numeric flag needs a maximum (help: {help!r})")
    meta = {"help": help, "minimum": minimum, "choices": choices, "positive": positive,
            "maximum": maximum}
    return dataclasses.field(default=default, metadata=meta)


def number_problem(opt: str, value: float, meta: Any) -> str | None:
    """What is wrong with a numeric value of flag `opt` under its declared bounds
    (`meta`: positive, minimum, maximum), or None."""
    kind = "integer" if isinstance(value, int) else "number"
    if not math.isfinite(value):
        return f"{opt} must be a finite {kind}, got {value}"
    if meta.get("positive") and not value > 0:
        return f"{opt} must be a positive {kind}, got {value}"
    if meta.get("minimum") is not None and not value >= meta["minimum"]:
        return f"{opt} must be at least {_shown(meta['minimum'])}, got {value}"
    if meta.get("maximum") is not None and not value <= meta["maximum"]:
        return f"{opt} must be at most {_shown(meta['maximum'])}, got {value}"
    return None


def _shown(x: float) -> str:
    return str(x) if isinstance(x, int) else f"{x:g}"


def describe_bounds(meta: Any) -> str:
    """The accepted range of a numeric flag in words, for its --help."""
    low = "> 0" if meta.get("positive") else (
        f">= {_shown(meta['minimum'])}" if meta.get("minimum") is not None else "")
    high = f"<= {_shown(meta['maximum'])}" if meta.get("maximum") is not None else ""
    return ", ".join(x for x in (low, high) if x)


def _field_problem(name: str, value: Any, meta: Any) -> str | None:
    opt = "--" + name.replace("_", "-")
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return number_problem(opt, value, meta)
    choices = meta.get("choices")
    if choices:
        items = value if isinstance(value, tuple) else (value,)
        if not items or any(x not in choices for x in items):
            what = "a comma-separated subset of" if isinstance(value, tuple) else "one of"
            return f"{opt} must be {what} {','.join(choices)}, got {','.join(map(str, items))}"
    return None


def problems(settings: Any) -> list[str]:
    """Everything wrong with `settings`: its fields' declared checks, then the
    class's own `extra_problems()` (cross-field and memory checks), if any."""
    out = []
    for f in dataclasses.fields(settings):
        problem = _field_problem(f.name, getattr(settings, f.name), f.metadata)
        if problem:
            out.append(problem)
    extra = getattr(settings, "extra_problems", None)
    if not out and extra is not None:
        out += extra()
    return out


def seed_flag(help: str = "random seed") -> Any:
    """The random seed's flag: 0 to 2**32 - 1."""
    return flag(0, help, minimum=0, maximum=SEED_MAX)


def devices_flag(help: str = "JAX devices to spread the runs over") -> Any:
    """The device count's flag: 0 means all of them."""
    return flag(0, f"{help} (0: all; on a CPU, one per core)", minimum=0, maximum=DEVICES_MAX)


def chunk_flag(default: int) -> Any:
    """The chunk's flag: rows per vmapped chunk on each device, 1 to 65536 (a robot's
    sweep picks its own default; a world's arithmetic is the same bits at any chunk)."""
    return flag(default, "rows per vmapped chunk on each device", positive=True, maximum=65536)


def host_memory_bytes() -> int:
    """Physical memory of this host."""
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (AttributeError, OSError, ValueError):
        return 8 << 30


def memory_problem(need_bytes: float, what: str) -> str | None:
    """A line saying that `need_bytes` for `what` cannot fit here, or None."""
    have = host_memory_bytes() * MEMORY_SHARE
    if need_bytes <= have:
        return None
    return (f"{what} needs {need_bytes / 2**30:,.1f} GiB, more than the "
            f"{have / 2**30:,.1f} GiB this host can give a run")


def device_problem(requested: int) -> str | None:
    """A line saying that `requested` devices (0: all) cannot be had here, or None."""
    limit = devices.device_limit()
    if requested < 0:
        return f"--devices must be 0 (all) or positive, got {requested}"
    if requested > limit:
        return (f"--devices {requested}: this host can give {limit} device(s) "
                f"({devices.limit_reason()})")
    return None


def impulse_count(resolution: float, max_impulse: float) -> int:
    """How many impulses resolution, 2·resolution, ... up to max_impulse there are."""
    return int(max_impulse / resolution + 1e-9)


@dataclasses.dataclass(frozen=True)
class GridSettings:
    """The push grid every sweep shares: directions x impulses, and how to run it.
    A robot's sweep settings subclass it with their own defaults and fields."""

    directions: int = flag(12, "push directions, evenly spaced (12: every 30 deg)", positive=True,
                           maximum=3600)
    resolution: float = flag(1.0, "impulse step, N·s", positive=True, maximum=1000.0)
    max_impulse: float = flag(50.0, "largest impulse tried, N·s", positive=True,
                             maximum=IMPULSE_MAX)
    seed: int = seed_flag("random seed: the same seed gives the same table")
    chunk: int = chunk_flag(256)
    devices: int = devices_flag("JAX devices to spread the work over")

    BYTES_PER_CELL = 512  # host copies of a cell's push, key and outcomes, generously

    @property
    def cells(self) -> int:
        return self.directions * impulse_count(self.resolution, self.max_impulse)

    def grid_problems(self) -> list[str]:
        """The grid's own checks: its impulses, its memory and the device count."""
        out = []
        if self.max_impulse < self.resolution:
            out.append(f"--max-impulse ({self.max_impulse}) must be at least "
                       f"--resolution ({self.resolution})")
        else:
            out.append(memory_problem(self.cells * self.BYTES_PER_CELL,
                                      f"a grid of {self.cells:,} pushes"))
        out.append(device_problem(self.devices))
        return [p for p in out if p]

    def extra_problems(self) -> list[str]:
        return self.grid_problems()

    def resolved(self) -> "GridSettings":
        """The settings with any 'auto' field filled in (none here)."""
        return self
