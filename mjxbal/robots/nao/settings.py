"""The `nao` sweep's and study's settings and their checks (JAX-free)."""
from __future__ import annotations

import dataclasses

from mjxbal.settings import (
    EPISODES_MAX,
    RUNS_MAX,
    GridSettings,
    device_problem,
    devices_flag,
    flag,
    memory_problem,
    seed_flag,
)

PARTS = ("paper", "soles", "variants")
RUN_BYTES = 8 << 20  # one DQN run's replay memory, nets and Adam state, generously


@dataclasses.dataclass(frozen=True)
class NaoSweepSettings(GridSettings):
    """The grid, the DQN runs trained before it, and the horizon a push must be
    survived for."""

    resolution: float = flag(0.1, "impulse step, N·s", positive=True, maximum=100.0)
    max_impulse: float = flag(3.0, "largest impulse tried, N·s", positive=True, maximum=100.0)
    episodes: int = flag(100, "DQN training episodes per seed (the paper's)", positive=True,
                         maximum=EPISODES_MAX)
    seeds: int = flag(8, "DQN runs trained", positive=True, maximum=RUNS_MAX)
    horizon: float = flag(3.0, "seconds the robot must stay up after the push", positive=True,
                          maximum=600.0)
    train_steps: int = flag(6000, "control-step budget per DQN run", positive=True,
                            maximum=100_000_000)
    segment: int = 500  # control steps per checkpointed training piece

    def extra_problems(self) -> list[str]:
        out = self.grid_problems()
        out.append(memory_problem(self.seeds * RUN_BYTES, f"{self.seeds} DQN runs"))
        return [p for p in out if p]


@dataclasses.dataclass(frozen=True)
class NaoStudySettings:
    """The paper's runs and the studies past it (docs/experiments.md, "The nao experiments")."""

    seeds: int = flag(32, "DQN runs per setting", positive=True, maximum=RUNS_MAX)
    episodes: int = flag(100, "training episodes per run", positive=True, maximum=EPISODES_MAX)
    max_steps: int = flag(6000, "control-step budget per run", positive=True,
                          maximum=100_000_000)
    parts: tuple[str, ...] = flag(PARTS, "what to run", choices=PARTS)
    seed: int = seed_flag()
    devices: int = devices_flag()
    segment: int = 500          # control steps per checkpointed training piece
    starts: int = 4             # nudged starts per greedy evaluation
    eval_steps: int = 200       # the paper's Figure 7: 200 actions, 17.2 s
    adhoc_steps: int = 300      # the paper's Figure 5: 300 actions, 15.5 s
    # What a reading (`study.READINGS`) may change; None = the DQN recipe's default.
    sole: str = ""              # a `soles.candidates()` name; "" = the one the rule picks
    pole_dampratio: float = 0.2
    upright_bonus: float = 0.0
    start_angle: float = 0.0
    episode_factor: int = 1     # episodes and step budget times this
    eps0: float = 1.0
    min_replay: int | None = None
    train_every: int | None = None
    copy_every: int | None = None
    double_dqn: float | None = None
    bellman_blend: float | None = None
    gamma: float | None = None

    def extra_problems(self) -> list[str]:
        groups = 10  # the largest group: the readings that differ only in the DQN's Hyper
        out = [device_problem(self.devices),
               memory_problem(self.seeds * groups * RUN_BYTES, f"{self.seeds} runs per setting")]
        return [p for p in out if p]

    def resolved(self) -> "NaoStudySettings":
        return self
