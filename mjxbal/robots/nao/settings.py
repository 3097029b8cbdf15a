"""The `nao` sweep's and study's settings and their checks (JAX-free)."""
from __future__ import annotations

import dataclasses

from mjxbal.settings import GridSettings, device_problem, flag, memory_problem

PARTS = ("paper", "soles", "variants")
RUN_BYTES = 8 << 20  # one DQN run's replay memory, nets and Adam state, generously


@dataclasses.dataclass(frozen=True)
class NaoSweepSettings(GridSettings):
    """The grid, the DQN runs trained before it, and the horizon a push must be
    survived for."""

    resolution: float = flag(0.1, "impulse step, N·s", positive=True)
    max_impulse: float = flag(3.0, "largest impulse tried, N·s", positive=True)
    episodes: int = flag(100, "DQN training episodes per seed (the paper's)", positive=True)
    seeds: int = flag(8, "DQN runs trained", positive=True)
    horizon: float = flag(3.0, "seconds the robot must stay up after the push", positive=True)
    train_steps: int = flag(6000, "control-step budget per DQN run", positive=True)
    segment: int = 500  # control steps per checkpointed training piece

    def extra_problems(self) -> list[str]:
        out = self.grid_problems()
        out.append(memory_problem(self.seeds * RUN_BYTES, f"{self.seeds} DQN runs"))
        return [p for p in out if p]


@dataclasses.dataclass(frozen=True)
class NaoStudySettings:
    """The paper's runs and the studies past it (README, "The nao experiments")."""

    seeds: int = flag(32, "DQN runs per setting", positive=True)
    episodes: int = flag(100, "training episodes per run", positive=True)
    max_steps: int = flag(6000, "control-step budget per run", positive=True)
    parts: tuple[str, ...] = flag(PARTS, "what to run", choices=PARTS)
    seed: int = flag(0, "random seed")
    devices: int = flag(0, "JAX devices to spread the runs over (0: all; on a CPU, one "
                        "per core)", minimum=0)
    segment: int = 500          # control steps per checkpointed training piece
    starts: int = 4             # nudged starts per greedy evaluation
    eval_steps: int = 200       # the paper's Figure 7: 200 actions, 17.2 s
    adhoc_steps: int = 300      # the paper's Figure 5: 300 actions, 15.5 s

    def extra_problems(self) -> list[str]:
        groups = 4 + 3  # the largest group: the eps0 rows and the variants share a program
        out = [device_problem(self.devices),
               memory_problem(self.seeds * groups * RUN_BYTES, f"{self.seeds} runs per setting")]
        return [p for p in out if p]

    def resolved(self) -> "NaoStudySettings":
        return self
