"""The `arm` study's settings and their checks (JAX-free)."""
from __future__ import annotations

import dataclasses

from mjxbal.settings import (
    EPISODES_MAX,
    RUNS_MAX,
    device_problem,
    devices_flag,
    flag,
    memory_problem,
    seed_flag,
)

PARTS = ("hammer", "whiteboard")
RUN_BYTES = 12 ** 4 * 4 * 4 + (1 << 20)  # one run's Q-table, records and state


@dataclasses.dataclass(frozen=True)
class ArmStudySettings:
    """Monte Carlo hammering (runs per velocity window, their budgets, the torque) and
    the whiteboard (demonstrations, the model's fit)."""

    seeds: int = flag(64, "Monte Carlo runs per velocity window", positive=True,
                      maximum=RUNS_MAX)
    episodes: int = flag(1000, "episode budget per run", positive=True, maximum=EPISODES_MAX)
    train_steps: int = flag(150_000, "control-step budget per run (3 ms steps)", positive=True,
                            maximum=1_000_000_000)
    torque: float = flag(4.0, "N·m of a motor switched on (at most the motors' 24.8 N·m peak)",
                         positive=True, maximum=24.8)
    parts: tuple[str, ...] = flag(PARTS, "what to run", choices=PARTS)
    demos: int = flag(64, "whiteboard demonstrations (a quarter held out)", minimum=2,
                      maximum=100_000)
    fit_steps: int = flag(1500, "Adam steps fitting the LSTM dynamics model", positive=True,
                          maximum=10_000_000)
    seed: int = seed_flag()
    devices: int = devices_flag()
    segment: int = 2000         # control steps per checkpointed training piece
    streak: int = 100           # consecutive in-window strikes that count as learned

    def extra_problems(self) -> list[str]:
        out = [device_problem(self.devices),
               memory_problem(2 * self.seeds * (RUN_BYTES + self.episodes * 64),
                              f"{2 * self.seeds} Monte Carlo runs")]
        return [p for p in out if p]

    def resolved(self) -> "ArmStudySettings":
        return self
