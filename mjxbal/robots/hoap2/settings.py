"""The `hoap2` sweep's and study's settings and their checks (JAX-free)."""
from __future__ import annotations

import dataclasses

from mjxbal.settings import GridSettings, device_problem, flag

PARTS = ("teaching", "pulls")


@dataclasses.dataclass(frozen=True)
class Hoap2SweepSettings(GridSettings):
    """The grid of pushes on the chest of the standing robot, ankle strategy alone
    against ankle + hip, and the horizon a push must be survived for."""

    resolution: float = flag(0.25, "impulse step, N·s", positive=True)
    max_impulse: float = flag(4.0, "largest impulse tried, N·s", positive=True)
    chunk: int = flag(64, "rows per vmapped chunk on each device", positive=True)
    horizon: float = flag(2.0, "seconds the robot must stay up after the push", positive=True)
    push_time: float = 0.2      # s after the start
    push_duration: float = 0.1  # s


@dataclasses.dataclass(frozen=True)
class Hoap2StudySettings:
    """The paper's experiment: four demonstrations, the PD-attractor model of each, their
    reproduction by hybrid position/force control; and the largest steady pull on the
    hand held by the ankle strategy alone and with the hip strategy."""

    components: int = flag(50, "PD attractors per model (the paper's K)", positive=True)
    samples: int = flag(500, "samples each demonstration is recorded at (the paper's 500)",
                        minimum=20)
    pull_rate: float = flag(2.0, "N/s the steady pull on the hand grows at", positive=True)
    directions: int = flag(8, "pull directions, evenly spaced", positive=True)
    parts: tuple[str, ...] = flag(PARTS, "what to run", choices=PARTS)
    seed: int = flag(0, "random seed")
    devices: int = flag(0, "JAX devices to spread the runs over (0: all; on a CPU, one "
                        "per core)", minimum=0)
    chunk: int = 16             # episodes per vmapped chunk on each device
    max_pull_time: float = 15.0  # s a pull grows for before the run stops

    def extra_problems(self) -> list[str]:
        return [p for p in [device_problem(self.devices)] if p]

    def resolved(self) -> "Hoap2StudySettings":
        return self
