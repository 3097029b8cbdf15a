"""How many JAX devices mjxbal's batches are spread over.

On a CPU, JAX shows one device by default, and XLA's own intra-op threading does not
keep every core busy with a vmapped MJX step, while each extra CPU device runs its
share of the batch on a core of its own (docs/speed.md, "More devices", has the measured
speed-up). The command-line entry points therefore split the host into one CPU device
per core before JAX starts; library users do the same with `use_cpu_cores()` right
after `import jax`, or set it themselves. Importing this module does not import JAX.
"""
from __future__ import annotations

import os
import platform
import re
import subprocess
import sys

# XLA:CPU may contract a multiply and an add into one fused multiply-add where it
# vectorises a loop, but not in the loop's scalar remainder, so a row's last bits would
# depend on how many rows are batched with it (the vmap width: the chunk size).
# Compiled for AVX, without FMA, a row is the same bits at any width from 2 rows up
# (measured for every robot; one row alone is another program), so a learner cannot turn
# a chunk size's round-off into another trajectory. A program split over several
# devices still may round apart (see `batching`). Measured: the same bench speed.
EXACT_FLAG = "--xla_cpu_max_isa=AVX"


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


def backends_started() -> bool:
    """Whether JAX's backends have started (after which XLA_FLAGS and the CPU device
    count no longer take effect), asked through the public config: changing the device
    count is refused once they have, and is undone at once when it is not. Without JAX
    imported they have not (and JAX is not imported to ask)."""
    if "jax" not in sys.modules:
        return False
    import jax

    now = jax.config.jax_num_cpu_devices
    try:
        jax.config.update("jax_num_cpu_devices", 1 if now != 1 else 2)
    except RuntimeError:
        return True
    jax.config.update("jax_num_cpu_devices", now)
    return False


def exact_arithmetic() -> bool:
    """Compile without fused multiply-adds (`EXACT_FLAG` added to XLA_FLAGS, x86-64
    only), so that a row of a batch is the same bits whatever the batch's width;
    before JAX's backends start (the command lines call it first, `import mjxbal.envs`
    too). MJXBAL_EXACT=0, or an XLA_FLAGS that sets `xla_cpu_max_isa` itself, leaves the
    flags alone. Returns whether the flag is in force."""
    flags = os.environ.get("XLA_FLAGS", "")
    if "xla_cpu_max_isa" in flags:
        return EXACT_FLAG in flags
    if os.environ.get("MJXBAL_EXACT", "1") == "0" or platform.machine() not in ("x86_64", "AMD64"):
        return False
    if backends_started():
        return False
    os.environ["XLA_FLAGS"] = f"{flags} {EXACT_FLAG}".strip()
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
    exact_arithmetic()
    use_cpu_cores(cores or host_cores())
    return resolve(requested)


# The flags mjxbal itself sets: XLA knows them, so a job with only these needs no check.
_OWN_FLAGS = re.compile(r"--xla_force_host_platform_device_count=\d+|" + re.escape(EXACT_FLAG))
_FATAL_LINE = re.compile(r"^F\d{4} [\d:.]+\s+\d+ [^\]]*\] (.*)$", re.M)


def xla_flags_problem() -> str | None:
    """What XLA says of the user's XLA_FLAGS, or None if they are fine. XLA ends the
    process at its first job on a flag it does not know, with its message on file
    descriptor 2, which the command lines send to a log file; so before a job starts,
    flags beyond mjxbal's own are tried in a short child process (only then: it costs
    an import of JAX)."""
    flags = os.environ.get("XLA_FLAGS", "")
    if not _OWN_FLAGS.sub("", flags).strip():
        return None
    child = subprocess.run([sys.executable, "-c", "import jax; jax.devices()"],
                           capture_output=True, text=True, env=dict(os.environ))
    if child.returncode == 0:
        return None
    said = _FATAL_LINE.findall(child.stderr) or child.stderr.strip().splitlines()[-1:]
    return f"XLA_FLAGS: {said[-1] if said else 'XLA could not start with them'}"
