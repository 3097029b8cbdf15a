"""The slider sweep's settings (JAX-free): a grid along the rail only."""
import dataclasses

from mjxbal.settings import GridSettings, flag


@dataclasses.dataclass(frozen=True)
class SliderSweepSettings(GridSettings):
    directions: int = flag(1, "push directions (the rail: one)", positive=True, maximum=1)
    resolution: float = flag(1.0, "impulse step, N·s", positive=True, maximum=100.0)
    max_impulse: float = flag(12.0, "largest impulse tried, N·s", positive=True, maximum=100.0)
    chunk: int = flag(8, "rows per vmapped chunk on each device", positive=True, maximum=4096)
