"""The slider's settings (JAX-free): a sweep along the rail only, and a study of the
brake under two readings."""
import dataclasses

from mjxbal.settings import GridSettings, devices_flag, flag, seed_flag


@dataclasses.dataclass(frozen=True)
class SliderSweepSettings(GridSettings):
    directions: int = flag(1, "push directions (the rail: one)", positive=True, maximum=1)
    resolution: float = flag(1.0, "impulse step, N·s", positive=True, maximum=100.0)
    max_impulse: float = flag(12.0, "largest impulse tried, N·s", positive=True, maximum=100.0)
    chunk: int = flag(8, "rows per vmapped chunk on each device", positive=True, maximum=4096)


@dataclasses.dataclass(frozen=True)
class SliderStudySettings:
    brake: float = flag(12.0, "the brake's gain k, N·s/m", positive=True, maximum=1000.0)
    max_impulse: float = flag(12.0, "largest impulse tried, N·s", positive=True, maximum=100.0)
    seed: int = seed_flag()
    devices: int = devices_flag()

    def resolved(self) -> "SliderStudySettings":
        return self
