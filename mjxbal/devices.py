"""How many JAX devices mjxbal's batches are spread over.

On a CPU, JAX shows one device by default, and XLA's own intra-op threading does not
keep every core busy with a vmapped MJX step, while each extra CPU device runs its
share of the batch on a core of its own (README, "More devices", has the measured
speed-up). The command-line entry points therefore split the host into one CPU device
per core before JAX starts; library users do the same with `use_cpu_cores()` right
after `import jax`, or set it themselves. Importing this module does not import JAX.
"""
from __future__ import annotations

import os
import re


def host_cores() -> int:
    """Cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def use_cpu_cores(count: int = 0) -> bool:
    """Give the JAX CPU backend `count` devices (0: one per core), unless JAX has
    started already or XLA_FLAGS sets the count itself. Returns whether it did."""
    import jax

    if "xla_force_host_platform_device_count" in os.environ.get("XLA_FLAGS", ""):
        return False
    try:
        jax.config.update("jax_num_cpu_devices", count or host_cores())
    except RuntimeError:   # the backends have started: the count is what it is
        return False
    return True


def resolve(devices: int = 0) -> int:
    """`devices` (0: all JAX sees), checked against what JAX sees."""
    import jax

    seen = len(jax.devices())
    if devices < 0 or devices > seen:
        raise ValueError(f"devices={devices}, but JAX sees {seen} device(s)")
    return devices or seen


def forced_count() -> int | None:
    """The CPU device count XLA_FLAGS forces, if it does."""
    found = re.search(r"xla_force_host_platform_device_count=(\d+)",
                      os.environ.get("XLA_FLAGS", ""))
    return int(found.group(1)) if found else None


def device_limit() -> int:
    """The most devices a command line may ask for here, without starting JAX: the
    count XLA_FLAGS forces, or one CPU device per core."""
    return forced_count() or host_cores()


def limit_reason() -> str:
    return "XLA_FLAGS forces that many" if forced_count() else "one CPU device per core"


def start(requested: int = 0, cores: int = 0) -> int:
    """For the command-line entry points, before any JAX work: one CPU device per core
    (`cores` of them; 0: this host's), then check `requested` (0: all) against what JAX
    sees. Returns the devices to use; raises ValueError with a one-line reason."""
    use_cpu_cores(cores or host_cores())
    return resolve(requested)
