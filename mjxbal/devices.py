"""How many JAX devices mjxbal's batches are spread over.

On a CPU, JAX shows one device by default and XLA's own intra-op threading kept the
MJX step at about 1.4 of this machine's 2 cores, while each extra CPU device runs its
share of the batch on a core of its own: the `ars` training loop ran 1.9-2.4x faster
split over 2 devices than on 1 (`python -m mjxbal.bench --devices 1` vs `--devices 2`).
The command-line entry points therefore split the host into one CPU device per core
before JAX starts; library users do the same with `use_cpu_cores()` right after
`import jax`, or set it themselves.
"""
from __future__ import annotations

import os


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
    from jax._src import xla_bridge

    if "xla_force_host_platform_device_count" in os.environ.get("XLA_FLAGS", ""):
        return False
    if xla_bridge.backends_are_initialized():
        return False
    jax.config.update("jax_num_cpu_devices", count or host_cores())
    return True


def resolve(devices: int = 0) -> int:
    """`devices` (0: all JAX sees), checked against what JAX sees."""
    import jax

    seen = len(jax.devices())
    if devices < 0 or devices > seen:
        raise ValueError(f"devices={devices}, but JAX sees {seen} device(s)")
    return devices or seen


def start(requested: int = 0) -> int:
    """For the command-line entry points, before any JAX work: one CPU device per core
    (or `requested`, if more), then check `requested` (0: all) against what JAX sees.
    Returns the devices to use; raises ValueError with a one-line reason."""
    use_cpu_cores(max(requested, host_cores()))
    return resolve(requested)
