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

PARTS = ("hammer", "readings", "whiteboard")
DEFAULT_PARTS = ("hammer", "whiteboard")
RUN_BYTES = 12 ** 4 * 4 * 4 + (1 << 20)  # one run's Q-table, records and state


@dataclasses.dataclass(frozen=True)
class ArmStudySettings:
    """Monte Carlo hammering (runs per velocity window, their budgets, the torque) and
    the whiteboard (demonstrations, the model's fit). Part `hammer` runs the reading
    the page names faithful; `readings` the others beside it (`study.READINGS`)."""

    seeds: int = flag(32, "Monte Carlo runs per velocity window, the faithful reading",
                      positive=True, maximum=RUNS_MAX)
    reading_seeds: int = flag(16, "runs per velocity window for each other reading",
                              positive=True, maximum=RUNS_MAX)
    episodes: int = flag(1000, "episode budget per run", positive=True, maximum=EPISODES_MAX)
    train_steps: int = flag(150_000, "control-step budget per run (3 ms steps)", positive=True,
                            maximum=1_000_000_000)
    torque: float = flag(4.0, "N·m of a motor switched on (at most the motors' 24.8 N·m peak)",
                         positive=True, maximum=24.8)
    parts: tuple[str, ...] = flag(DEFAULT_PARTS, "what to run", choices=PARTS)
    demos: int = flag(64, "whiteboard demonstrations (a quarter held out)", minimum=2,
                      maximum=100_000)
    fit_steps: int = flag(1500, "Adam steps fitting the LSTM dynamics model", positive=True,
                          maximum=10_000_000)
    seed: int = seed_flag()
    devices: int = devices_flag()
    segment: int = 2000         # control steps per checkpointed training piece
    streak: int = 100           # consecutive in-window strikes that count as learned
    # What a reading (`study.READINGS`) may change; the defaults are the faithful reading.
    decide: str = "state change"    # or "control step": when the agent picks an action
    control_ms: float = 3.0         # the control period the state is sampled at
    epsilon_draw: str = "decision"  # or "episode": when epsilon meets a random value
    energy: str = "per state change"  # or "integrated": Table III's energy term
    window_on: str = "end effector z (m/s)"  # or a motor's rate: `hammer.WINDOW_ON`

    def extra_problems(self) -> list[str]:
        runs = 2 * (self.seeds + 6 * self.reading_seeds)  # the largest group of readings
        out = [device_problem(self.devices),
               memory_problem(runs * (RUN_BYTES + self.episodes * 96),
                              f"{runs} Monte Carlo runs")]
        return [p for p in out if p]

    def resolved(self) -> "ArmStudySettings":
        return self
