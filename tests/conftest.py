"""Shared fixtures: one `ars` env per test session, so its MJX functions compile once."""
import os
import sys
import tempfile

import pytest

# Headless drawing for the clip tests: MuJoCo picks its GL back end when it is first
# imported, which collection does before any test module could set it.
os.environ.setdefault("MUJOCO_GL", "egl")

from mjxbal import compile_cache, devices  # noqa: E402

# XLA:CPU without fused multiply-adds, as the command lines and `import mjxbal.envs` ask
# (`devices.exact_arithmetic`): set before any test starts JAX, and inherited by the
# subprocesses the tests run.
devices.exact_arithmetic()

# One persistent XLA compilation cache for this test session, shared with the sweep
# subprocesses, so that a program compiled once is not compiled again.
# The folder is named after this CPU (see mjxbal.compile_cache): /tmp may be shared.
_CACHE = compile_cache.cache_dir(os.path.join(tempfile.gettempdir(), f"mjxbal-test-jax-cache-{os.getuid()}"))
os.environ.setdefault("JAX_COMPILATION_CACHE_DIR", _CACHE)
os.environ.setdefault("JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS", "0")


@pytest.fixture(scope="session")
def ars_env():
    from mjxbal import envs
    return envs.make("ars")


@pytest.fixture(scope="session")
def python():
    return sys.executable
