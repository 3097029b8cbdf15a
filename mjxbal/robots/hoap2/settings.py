"""The `hoap2` sweep's and study's settings and their checks (JAX-free)."""
from __future__ import annotations

import dataclasses

from mjxbal.settings import (
    GridSettings,
    chunk_flag,
    device_problem,
    devices_flag,
    flag,
    memory_problem,
    seed_flag,
)

EPISODE_BYTES = 256 << 10  # one pull episode's state and trace, generously

PARTS = ("teaching", "readings", "pulls")
DEFAULT_PARTS = ("teaching", "pulls")


@dataclasses.dataclass(frozen=True)
class Hoap2SweepSettings(GridSettings):
    """The grid of pushes on the chest of the standing robot, ankle strategy alone
    against ankle + hip, and the horizon a push must be survived for."""

    resolution: float = flag(0.25, "impulse step, N·s", positive=True, maximum=100.0)
    max_impulse: float = flag(4.0, "largest impulse tried, N·s", positive=True, maximum=100.0)
    chunk: int = chunk_flag(64)
    horizon: float = flag(2.0, "seconds the robot must stay up after the push", positive=True,
                          maximum=600.0)
    push_time: float = 0.2      # s after the start
    push_duration: float = 0.1  # s


@dataclasses.dataclass(frozen=True)
class Hoap2StudySettings:
    """The paper's experiment: the board's pose from three touches, four demonstrations,
    the PD-attractor model of each, their reproduction by hybrid position/force control
    on the taught board and on moved, turned ones; and the largest steady pull on the
    hand held by the ankle strategy alone and with the hip strategy. Part `teaching`
    runs the reading the page names faithful, `readings` the others beside it
    (`study.READINGS`)."""

    components: int = flag(50, "PD attractors per model (the paper's K)", positive=True,
                           maximum=1000)
    samples: int = flag(500, "samples each demonstration is recorded at (the paper's 500)",
                        minimum=20, maximum=100_000)
    pull_rate: float = flag(2.0, "N/s the steady pull on the hand grows at", positive=True,
                             maximum=1000.0)
    directions: int = flag(8, "pull directions, evenly spaced", positive=True, maximum=360)
    parts: tuple[str, ...] = flag(DEFAULT_PARTS, "what to run", choices=PARTS)
    seed: int = seed_flag()
    devices: int = devices_flag()
    chunk: int = 16             # episodes per vmapped chunk on each device
    max_pull_time: float = 15.0  # s a pull grows for before the run stops
    # What a reading (`study.READINGS`) may change; the defaults are the faithful reading
    # (`envs.hoap2.reproduce` says what each does).
    force_kp: float = 2.0       # N of press per N the feet's estimate is short
    force_ki: float = 4.0       # 1/s, its integral
    zmp_feedback: float = 0.0   # the ZMP-recentring share (the loop built before)
    carry: float = 1.0          # 1: the ankles leave the force's moment to the lean
    com_limit: float = -0.01    # m the CoM may lean past the toes (negative: inside the soles)
    zmp_margin: float = 0.01    # m the ZMP is kept inside the heel and the toe
    demo_speed: float = 0.0     # m/s peak of the demonstrations (0: as scripted, slower)
    split_roll: bool = True     # False: the ankle rolls take the whole lateral moment (as built before)
    teach_hip: int = 2          # hip strategy touched and taught: 2 RNS (the paper's), 1 the rule

    def extra_problems(self) -> list[str]:
        out = [device_problem(self.devices),
               memory_problem(3 * self.directions * EPISODE_BYTES, f"{self.directions} pull "
                              "directions, three balance strategies")]
        return [p for p in out if p]

    def resolved(self) -> "Hoap2StudySettings":
        return self
