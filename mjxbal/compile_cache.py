"""Where compiled XLA programs are kept between runs.

XLA:CPU programs are compiled for the host's instruction set; loading one compiled on
another CPU can crash with SIGILL (XLA only warns). Home directories and /tmp are often
shared between machines, so the cache lives in a folder named after this host's CPU
features and the jax version. (On this project's dev machine XLA also logs "Target
machine feature +prefer-no-gather is not supported" when it loads its own entries: those
are tuning flags missing from the host's feature list, not another CPU; harmless.)
"""
from __future__ import annotations

import hashlib
import os
import platform


def host_tag() -> str:
    """A short hash of this CPU's feature flags, machine type and jax version."""
    import jax

    flags = ""
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("flags"):
                    flags = line
                    break
    except OSError:
        pass
    text = f"{platform.machine()}|{platform.processor()}|{flags}|{jax.__version__}"
    return hashlib.sha1(text.encode()).hexdigest()[:12]


def cache_dir(base: str | None = None) -> str:
    """`base` / host tag; without `base`, $JAX_COMPILATION_CACHE_DIR as given (the
    user's explicit choice) or else ~/.cache/mjxbal/jax / host tag."""
    if base is None and os.environ.get("JAX_COMPILATION_CACHE_DIR"):
        return os.environ["JAX_COMPILATION_CACHE_DIR"]
    base = base or os.path.join(os.path.expanduser("~"), ".cache", "mjxbal", "jax")
    return os.path.join(base, host_tag())


OFF_VARIABLE = "MJXBAL_COMPILE_CACHE"   # set to 0: library use leaves the cache off
_decided = False                        # a command line (or the user) chose already


def enable(base: str | None = None, min_compile_secs: float = 1.0) -> str:
    """Turn on jax's persistent compilation cache in `cache_dir(base)`; returns it."""
    import jax

    global _decided
    _decided = True
    path = cache_dir(base)
    jax.config.update("jax_compilation_cache_dir", path)
    jax.config.update("jax_persistent_cache_min_compile_time_secs", min_compile_secs)
    return path


def keep_off() -> None:
    """Leave the cache off for this process (a command that measures compiling), even
    when a library call would otherwise turn it on."""
    global _decided
    _decided = True


def enable_for_library() -> str | None:
    """The cache for code that uses mjxbal as a library (`mjxbal.make`), so that a
    second run of the same script skips XLA's compiles: on, in `cache_dir()`, unless
    MJXBAL_COMPILE_CACHE=0, a command line decided already, or jax was given a cache folder
    of the user's own (kept). Returns the folder in use, or None."""
    import jax

    if _decided or os.environ.get(OFF_VARIABLE, "1") == "0":
        return None
    own = jax.config.jax_compilation_cache_dir
    if own:
        return own
    return enable()
