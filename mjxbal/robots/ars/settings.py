"""The `ars` sweep's settings and their checks (JAX-free: the command line checks them
before importing anything heavy)."""
from __future__ import annotations

import dataclasses

from mjxbal.envs.ars.layout import FEATURE_NAMES, NUM_ACTIONS
from mjxbal.settings import EPISODES_MAX, RUNS_MAX, GridSettings, flag, impulse_count, memory_problem

POLICIES = ("shared", "per-push")


@dataclasses.dataclass(frozen=True)
class ArsSweepSettings(GridSettings):
    """What to sweep and how hard to train (see README, "The sweep")."""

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
    spibb: float = flag(20.0, "SPIBB: the deployed table may pick only actions tried this "
                        "often in a state, and keeps the arms held where the arms-held "
                        "action was tried less (0: plain greedy)", minimum=0,
                        maximum=1e6)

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
        if not out:
            s = self.resolved()
            out.append(memory_problem(self.table_bytes(), f"--bins {s.bins} with --policy "
                                      f"{s.policy} (Q-tables)"))
        return [p for p in out if p]
