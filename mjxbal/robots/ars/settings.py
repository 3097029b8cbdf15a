"""The `ars` sweep's settings and their checks (JAX-free: the command line checks them
before importing anything heavy)."""
from __future__ import annotations

import dataclasses

from mjxbal.envs.ars.layout import FEATURE_NAMES, NUM_ACTIONS
from mjxbal.settings import (
    EPISODES_MAX,
    RUNS_MAX,
    SEED_MAX,
    GridSettings,
    chunk_flag,
    device_problem,
    devices_flag,
    flag,
    impulse_count,
    memory_problem,
)

POLICIES = ("shared", "per-push")
CONTROLLERS = ("baseline", "ars", "open_loop", "ppo")
PUSHES = ("uniform", "staircase")
UPDATES = ("average", "sequential")


@dataclasses.dataclass(frozen=True)
class ArsSweepSettings(GridSettings):
    """What to sweep and how hard to train (see docs/sweep.md)."""

    # 128, not the grid's 256: the default sweep steps faster (docs/speed.md, the levers
    # table), and a world's arithmetic is the same bits at any chunk
    chunk: int = chunk_flag(128)
    episodes: int = flag(4, "training episodes per env (shared) or per push cell (per-push)",
                         positive=True, maximum=EPISODES_MAX)
    envs: int = flag(256, "envs learning in parallel (shared protocol)", positive=True,
                      maximum=65536)
    policy: str = flag("shared", "shared: one Q-table over random pushes; per-push: the "
                       "paper's one table per push cell", choices=POLICIES)
    bins: int = flag(0, "discretiser cells per feature (0: 5 for shared, 3 for per-push, "
                     "whose one table per cell must fit in memory)", minimum=0,
                     maximum=64)
    seeds: int = flag(4, "independent learners (shared protocol), each with its own "
                      "table and --envs envs, trained in one program; the table reports "
                      "their median", positive=True, maximum=RUNS_MAX)
    authority: str = flag("off", "on: also push with every arm swing held from the start "
                          "(open loop), for the arms' authority per direction",
                          choices=("off", "on"))
    controllers: tuple[str, ...] = flag(
        ("baseline", "ars"), "what runs on the grid: baseline (arms held) and ars (the "
        "tabular learner) always; open_loop: every arm swing held from the push's start "
        "(the arms' authority, as --authority on); ppo: brax's PPO trained through "
        "mjxbal.compat.brax on continuous arms (--ppo-steps), shared protocol only",
        choices=CONTROLLERS)
    ppo_steps: int = flag(2_000_000, "PPO's training budget, env steps (--controllers ppo)",
                          positive=True, maximum=10**9)
    spibb: float = flag(20.0, "SPIBB: the deployed table may pick only actions tried this "
                        "often in a state, and keeps the arms held where the arms-held "
                        "action was tried less (0: plain greedy)", minimum=0,
                        maximum=1e6)

    pushes: str = flag("uniform", "training pushes (shared): uniform on [0, --max-impulse] in "
                       "every direction, or staircase: around the impulse each learner is "
                       "failing at, per direction sector, which it finds from its own "
                       "episodes", choices=PUSHES)
    update: str = flag("sequential", "transitions sharing a table cell in one batch: average "
                       "(one alpha step) or sequential (1 - (1 - alpha)^n, as n updates "
                       "in a row)", choices=UPDATES)
    epsilon: float = flag(0.03, "exploration rate of the learners' behaviour policy "
                          "(shared; the paper gives none)", minimum=0, maximum=1.0)
    control_dt: float = flag(0.02, "the learner's control period, s (the paper gives none)",
                             positive=True, maximum=0.5)
    ranges: float = flag(1.0, "the state grid's half-widths as a multiple of the env's "
                         "state scale (CoM 6 cm, 0.3 m/s, lean 0.15 rad, 0.6 rad/s)",
                         positive=True, maximum=100.0)

    def resolved(self) -> "ArsSweepSettings":
        if self.bins:
            return self
        return dataclasses.replace(self, bins=5 if self.policy == "shared" else 3)

    def table_bytes(self) -> int:
        """Memory of the Q-tables the settings ask for (one, or one per grid cell)."""
        s = self.resolved()
        tables = 2 * s.seeds   # a table and its visit counts per learner
        if s.policy == "per-push":
            tables = s.directions * impulse_count(s.resolution, s.max_impulse)
        return tables * s.bins ** len(FEATURE_NAMES) * NUM_ACTIONS * 4

    def extra_problems(self) -> list[str]:
        out = self.grid_problems()
        if not {"baseline", "ars"} <= set(self.controllers):
            out.append("--controllers: baseline and ars always run (the table's ratio is theirs)")
        if "ppo" in self.controllers and self.policy != "shared":
            out.append("--controllers ppo: with --policy shared (one controller for every push)")
        if not out:
            s = self.resolved()
            out.append(memory_problem(self.table_bytes(), f"--bins {s.bins} with --policy "
                                      f"{s.policy} (Q-tables)"))
        return [p for p in out if p]


PARTS = ("shared", "per-push", "authority")


@dataclasses.dataclass(frozen=True)
class ArsStudySettings:
    """The shared learner under each reading of the paper's open choices, and the
    paper's own per-push protocol (experiments/ars/README.md)."""

    seeds: int = flag(8, "learners per reading of the shared protocol", positive=True,
                      maximum=RUNS_MAX)
    per_push_seeds: int = flag(8, "learners per push cell (per-push protocol)",
                               positive=True, maximum=RUNS_MAX)
    per_push_episodes: int = flag(300, "training episodes per push cell", positive=True,
                                  maximum=EPISODES_MAX)
    per_push_every: int = flag(30, "episodes between two points of a learning curve",
                               positive=True, maximum=EPISODES_MAX)
    per_push_above: int = flag(3, "impulses above each direction's baseline threshold "
                               "(1 N·s apart) that learn a table", positive=True, maximum=20)
    parts: tuple[str, ...] = flag(PARTS, "what to run", choices=PARTS)
    seed: int = flag(1, "random seed; 1 by default: the readings are chosen on other "
                          "seeds than the default sweep's 0, which reports the choice", minimum=0,
                     maximum=SEED_MAX)
    devices: int = devices_flag()
    chunk: int = 256

    def extra_problems(self) -> list[str]:
        out = [device_problem(self.devices)]
        if self.per_push_episodes % self.per_push_every:
            out.append(f"--per-push-episodes ({self.per_push_episodes}) must be a multiple "
                       f"of --per-push-every ({self.per_push_every})")
        return [p for p in out if p]

    def resolved(self) -> "ArsStudySettings":
        return self
