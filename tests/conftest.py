"""Shared fixtures: one `ars` env per test session, so its MJX functions compile once."""
import os
import sys

import pytest

# Tests see the same two CPU cores as users; keep XLA from over-subscribing them.
os.environ.setdefault("XLA_FLAGS", "--xla_cpu_multi_thread_eigen=true")


@pytest.fixture(scope="session")
def ars_env():
    from mjxbal import envs
    return envs.make("ars")


@pytest.fixture(scope="session")
def python():
    return sys.executable
