"""The `darwin` sweep's and study's settings and their checks (JAX-free)."""
from __future__ import annotations

import dataclasses

from mjxbal.settings import (
    RUNS_MAX,
    GridSettings,
    device_problem,
    devices_flag,
    flag,
    memory_problem,
    seed_flag,
)

TRIALS_MAX = 100_000

PARTS = ("learning", "board", "ramps")
LEARNER_BYTES = 1 << 20  # one learner's table, trial records and env state, generously
EPISODE_BYTES = 64 << 10  # one evaluation episode's state and trace, generously


@dataclasses.dataclass(frozen=True)
class DarwinSweepSettings(GridSettings):
    """The grid of pushes on the walking robot, the learners trained before it, and the
    horizon a push must be survived for."""

    resolution: float = flag(0.1, "impulse step, N·s", positive=True, maximum=100.0)
    max_impulse: float = flag(1.5, "largest impulse tried, N·s", positive=True, maximum=100.0)
    seeds: int = flag(4, "learners trained (welded hips, then ankles); the RL column is "
                      "their median", positive=True, maximum=RUNS_MAX)
    trials: int = flag(30, "learning trials per learner with the hips", positive=True,
                       maximum=TRIALS_MAX)
    horizon: float = flag(3.0, "seconds the robot must stay up after the push",
                          positive=True, maximum=600.0)
    transfer_trials: int = 10   # trials on the ankles after the transfer
    push_time: float = 1.0      # s into the walk

    def extra_problems(self) -> list[str]:
        out = self.grid_problems()
        out.append(memory_problem(self.seeds * LEARNER_BYTES, f"{self.seeds} learners"))
        return [p for p in out if p]


@dataclasses.dataclass(frozen=True)
class DarwinStudySettings:
    """The paper's three experiments (docs/experiments.md, "The darwin experiments")."""

    seeds: int = flag(64, "learners (the learning curve's band is over them)", positive=True,
                      maximum=RUNS_MAX)
    trials: int = flag(100, "learning trials per learner with the hips (feet welded)",
                       positive=True, maximum=TRIALS_MAX)
    transfer_trials: int = flag(10, "more trials on the ankles after the transfer",
                                minimum=0, maximum=TRIALS_MAX)
    board_seeds: int = flag(16, "learners tested on the tilting board", positive=True,
                            maximum=RUNS_MAX)
    ramp_seeds: int = flag(8, "learners (and random approaches) per ramp and direction",
                           positive=True, maximum=RUNS_MAX)
    max_slope: int = flag(15, "steepest ramp tried, degrees (every degree from 0)",
                          minimum=0, maximum=30)
    parts: tuple[str, ...] = flag(PARTS, "what to run", choices=PARTS)
    seed: int = seed_flag()
    devices: int = devices_flag()
    max_trial_steps: int = 200  # RL steps (30 s) before a learning trial is cut off
    segment: int = 100          # RL steps per checkpointed learning piece
    chunk: int = 64             # episodes per vmapped chunk on each device

    def extra_problems(self) -> list[str]:
        out = [device_problem(self.devices)]
        if self.board_seeds > self.seeds or self.ramp_seeds > self.seeds:
            out.append(f"--board-seeds ({self.board_seeds}) and --ramp-seeds "
                       f"({self.ramp_seeds}) may not exceed --seeds ({self.seeds})")
        rows = 4 * (self.max_slope + 1) * self.ramp_seeds
        out.append(memory_problem(self.seeds * LEARNER_BYTES + rows * EPISODE_BYTES,
                                  f"{self.seeds} learners and {rows} ramp walks"))
        return [p for p in out if p]

    def resolved(self) -> "DarwinStudySettings":
        return self
