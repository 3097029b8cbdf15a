"""The `arm` study's settings and their checks (JAX-free)."""
from __future__ import annotations

import dataclasses

from mjxbal.settings import device_problem, flag, memory_problem

PARTS = ("hammer", "whiteboard")
RUN_BYTES = 12 ** 4 * 4 * 4 + (1 << 20)  # one run's Q-table, records and state


@dataclasses.dataclass(frozen=True)
class ArmStudySettings:
    """Monte Carlo hammering (runs per velocity window, their budgets, the torque) and
    the whiteboard (demonstrations, the model's fit)."""

    seeds: int = flag(64, "Monte Carlo runs per velocity window", positive=True)
    episodes: int = flag(1000, "episode budget per run", positive=True)
    train_steps: int = flag(150_000, "control-step budget per run (3 ms steps)", positive=True)
    torque: float = flag(4.0, "N·m of a motor switched on", positive=True)
    parts: tuple[str, ...] = flag(PARTS, "what to run", choices=PARTS)
    demos: int = flag(64, "whiteboard demonstrations (a quarter held out)", minimum=2)
    fit_steps: int = flag(1500, "Adam steps fitting the LSTM dynamics model", positive=True)
    seed: int = flag(0, "random seed")
    devices: int = flag(0, "JAX devices to spread the runs over (0: all; on a CPU, one "
                        "per core)", minimum=0)
    segment: int = 2000         # control steps per checkpointed training piece
    streak: int = 100           # consecutive in-window strikes that count as learned

    def extra_problems(self) -> list[str]:
        out = [device_problem(self.devices),
               memory_problem(2 * self.seeds * (RUN_BYTES + self.episodes * 64),
                              f"{2 * self.seeds} Monte Carlo runs")]
        return [p for p in out if p]

    def resolved(self) -> "ArmStudySettings":
        return self
