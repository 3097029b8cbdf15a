"""The coupled stack (jax, jaxlib, mujoco, mujoco-core, mujoco-mjx): pinned exactly in
pyproject.toml as in `mjxbal.stack`, every command line refuses a mismatched install in
one line (exit 2) before any work, and `import mjxbal.envs` raises one clear ImportError.
The mismatch is faked with a dist-info folder ahead of the real one on the path."""
import os
import re
import subprocess
import tomllib

import pytest

from mjxbal import stack

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _pyproject():
    with open(os.path.join(ROOT, "pyproject.toml"), "rb") as f:
        return tomllib.load(f)


def test_pyproject_pins_the_coupled_set_exactly():
    pins = {}
    for req in _pyproject()["project"]["dependencies"]:
        m = re.fullmatch(r"([A-Za-z0-9_.-]+)==([0-9.]+)", req.replace(" ", ""))
        if m:
            pins[m.group(1).lower()] = m.group(2)
    assert pins == stack.COUPLED


def test_every_other_dependency_has_an_upper_bound():
    project = _pyproject()["project"]
    reqs = project["dependencies"] + sum(project["optional-dependencies"].values(), [])
    for req in reqs:
        assert "==" in req or "<" in req, f"{req}: no upper bound"


def test_the_lock_holds_the_coupled_set_and_this_install_matches_it():
    with open(os.path.join(ROOT, stack.LOCK_FILE)) as f:
        lines = [ln.split("#")[0].strip() for ln in f]
    locked = dict(ln.lower().split("==", 1) for ln in lines if "==" in ln)
    for name, pin in stack.COUPLED.items():
        assert locked.get(name) == pin, name
    assert stack.problem() is None


def test_a_mismatch_is_named_with_its_fix():
    fake = {"mujoco": "4.1.0", "mujoco-core": "4.1.0"}
    line = stack.problem(lambda name: fake.get(name, stack.COUPLED[name]))
    assert "mujoco 4.1.0 is installed, 4.0.1 is needed" in line
    assert "pip install 'mujoco==4.0.1' 'mujoco-core==4.0.1'" in line
    assert "\n" not in line and "jax " not in line.split(";")[0]
    assert stack.problem(lambda name: stack.COUPLED[name]) is None
    assert "none is installed" in stack.problem(lambda name: "none" if name == "jax" else stack.COUPLED[name])


@pytest.fixture(scope="module")
def fake_mujoco(tmp_path_factory):
    """A PYTHONPATH on which mujoco's metadata says 4.1.0."""
    site = tmp_path_factory.mktemp("fake-site")
    info = site / "mujoco-4.1.0.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: mujoco\nVersion: 4.1.0\n")
    env = dict(os.environ, PYTHONPATH=str(site))
    return env


@pytest.mark.parametrize("argv", [["mjxbal.sweep", "--robot", "ars"], ["mjxbal.experiments", "arm"],
                                  ["mjxbal.bench"], ["mjxbal.render", "--direction", "0"]])
def test_every_command_line_names_the_mismatch(argv, fake_mujoco, python, tmp_path):
    r = subprocess.run([python, "-m", *argv], capture_output=True, text=True, env=fake_mujoco,
                       cwd=tmp_path, timeout=120)
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(lines) == 1, r.stderr
    assert "mujoco 4.1.0 is installed, 4.0.1 is needed" in lines[0] and "pip install" in lines[0]


def test_library_import_raises_one_clear_import_error(fake_mujoco, python):
    code = ("try:\n import mjxbal.envs\nexcept ImportError as e:\n print(e)\nelse:\n print('imported')")
    r = subprocess.run([python, "-c", code], capture_output=True, text=True, env=fake_mujoco,
                       timeout=120)
    assert r.returncode == 0 and "mujoco 4.1.0 is installed, 4.0.1 is needed" in r.stdout, r.stdout


# Private paths of other packages, each only where that package is pinned exactly (the
# coupled stack) and the public API has no equivalent: mujoco-mjx's solver internals in
# the physics step and its stage profile, jax's distributed client (the coordinator's
# key-value store and barrier) in the cluster's watchdog.
ALLOWED_PRIVATE = {"mjxbal/physics.py": "mujoco.mjx._src", "mjxbal/bench/profile.py": "mujoco.mjx._src",
                   "mjxbal/cluster.py": "jax._src"}


def test_no_private_name_of_another_package_is_used():
    private = re.compile(r"\b(?:brax|flax|optax|orbax|jax|mujoco)(?:\.\w+)*\._(?!_)\w+")
    for folder, _, files in os.walk(os.path.join(ROOT, "mjxbal")):
        for name in files:
            if not name.endswith(".py"):
                continue
            path = os.path.join(folder, name)
            rel = os.path.relpath(path, ROOT).replace(os.sep, "/")
            with open(path) as f:
                text = f.read()
            assert "_flatten_fn" not in text and "replay_buffers" not in text, rel
            found = [x for x in private.findall(text)
                     if not (rel in ALLOWED_PRIVATE and x.startswith(ALLOWED_PRIVATE[rel]))]
            assert not found, (rel, found)
