"""The coupled stack: the packages whose versions mjxbal is written against exactly, and
the check that the installed ones are those.

jax and jaxlib, mujoco (with the mujoco-core it brings) and mujoco-mjx move as one set:
`mjxbal.physics` calls mujoco-mjx's internals, mujoco-mjx reads the native `MjModel`'s
fields (mujoco 4.1.0 renamed one that mujoco-mjx 3.17.0 reads, `geom_solmix`), and jaxlib
0.10.0-0.10.2 deadlocks on the CPU for large vmapped MJX batches (jax#36927). A mismatch
is found here, before any work, and named in one line with the command that fixes it,
instead of surfacing as an AttributeError deep inside `mjx.put_model`.

Being pinned exactly is also what lets mjxbal use a private path of these packages where
their public API has no equivalent: mujoco-mjx's solver internals (`mjxbal.physics`, the
bench's stage profile) and jax's distributed client (`mjxbal.cluster`); no other private
name of any package is used (`tests/test_stack.py` checks).

`pyproject.toml` pins the same versions (`tests/test_stack.py` holds the two together).
Nothing here imports JAX or MuJoCo: the versions are read from the installed packages'
metadata."""
from __future__ import annotations

import importlib.metadata as metadata
from collections.abc import Callable

COUPLED: dict[str, str] = {
    "jax": "0.9.2",
    "jaxlib": "0.9.2",
    "mujoco": "4.0.1",
    "mujoco-core": "4.0.1",
    "mujoco-mjx": "3.17.0",
}
LOCK_FILE = "requirements.lock"


def _installed(package: str) -> str:
    try:
        return metadata.version(package)
    except metadata.PackageNotFoundError:
        return "none"


def mismatches(version_of: Callable[[str], str] = _installed) -> list[tuple[str, str, str]]:
    """(package, installed version, needed version) for each member of the coupled set
    that is not installed at its pin ("none" when it is not installed at all)."""
    found = ((name, version_of(name), pin) for name, pin in COUPLED.items())
    return [(name, have, pin) for name, have, pin in found if have != pin]


def problem(version_of: Callable[[str], str] = _installed) -> str | None:
    """One line naming every mismatch and the command that fixes it, or None."""
    wrong = mismatches(version_of)
    if not wrong:
        return None
    said = ", ".join(f"{name} {have} is installed, {pin} is needed" for name, have, pin in wrong)
    fix = " ".join(f"'{name}=={pin}'" for name, _, pin in wrong)
    return (f"{said} (jax, jaxlib, mujoco and mujoco-mjx move as one set); fix: "
            f"pip install {fix}  (or: pip install -c {LOCK_FILE} -e .)")


def require() -> None:
    """Raise ImportError with `problem()`'s line when the installed stack is not the pinned
    one. Called on `import mjxbal.envs`, so library use fails at once and clearly."""
    found = problem()
    if found:
        raise ImportError(f"mjxbal: {found}")
