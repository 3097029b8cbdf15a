"""The import graph, read from the code: layers from the bottom (infrastructure; envs
and agents, neither importing the other; loops; runner; robots; command lines), each
importing only layers below it; no command line imports another. And the env contract:
each robot's env meets `envs.contract.Env`, its State carries the metrics it declares."""
import ast
import pathlib

import pytest

PACKAGE = pathlib.Path(__file__).resolve().parents[1] / "mjxbal"
INFRA = {"files", "settings", "command", "console", "cluster", "devices", "batching", "compile_cache",
         "physics", "stack"}
LAYER = {"envs": 1, "agents": 1, "loops": 2, "runner": 3, "robots": 4, "render": 5,
         "sweep": 5, "experiments": 5, "bench": 5}
CLIS = {"sweep", "experiments", "bench", "render"}


def imports(path: pathlib.Path) -> set[str]:
    """The mjxbal top-level parts (`envs`, `loops`, `files`...) a module imports."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        names = []
        if isinstance(node, ast.ImportFrom) and node.module:
            names = [node.module + "." + a.name for a in node.names]
        elif isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        for name in names:
            parts = name.split(".")
            if parts[0] == "mjxbal" and len(parts) > 1:
                found.add(parts[1])
    return found


def part_of(path: pathlib.Path) -> str:
    rel = path.relative_to(PACKAGE).parts
    return rel[0] if len(rel) > 1 else path.stem


MODULES = sorted(p for p in PACKAGE.rglob("*.py"))


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(PACKAGE)))
def test_each_module_imports_only_layers_below(path):
    me = part_of(path)
    level = 0 if me in INFRA else LAYER.get(me)
    if level is None:  # mjxbal/__init__.py
        assert imports(path) == set()
        return
    for other in imports(path) - {me, "__version__"}:
        other_level = 0 if other in INFRA else LAYER[other]
        if level == 0:
            assert other in INFRA, f"{path.name}: infrastructure imports {other}"
        else:
            assert other_level < level, f"{me} imports {other}"
        assert not (me in CLIS and other in CLIS), f"CLI {me} imports CLI {other}"


@pytest.mark.parametrize("robot", ["ars", "nao", "arm", "arm_whiteboard"])
def test_envs_meet_the_contract(robot):
    import jax

    from mjxbal import envs
    from mjxbal.envs.contract import Env

    env = envs.make(robot)
    assert isinstance(env, Env)
    state = jax.eval_shape(env.reset, jax.random.PRNGKey(0), env.default_task())
    assert set(state.metrics) == set(env.metric_names)
    assert state.obs.shape == (env.observation_size,)
    assert env.n_substeps * float(env.mj_model.opt.timestep) == pytest.approx(env.control_dt)
