"""The import graph, read from the code: layers from the bottom (infrastructure; envs
and agents, neither importing the other; loops; runner; robots; command lines), each
importing only layers below it; no command line imports another; no file imports a file
that imports it back; and nothing robot-specific at the top of `envs/`."""
import ast
import pathlib

import pytest

PACKAGE = pathlib.Path(__file__).resolve().parents[1] / "mjxbal"
INFRA = {"files", "settings", "command", "console", "cluster", "devices", "batching", "compile_cache",
         "exported", "physics", "linalg", "stragglers", "stack", "registry"}
LAYER = {"envs": 1, "agents": 1, "loops": 2, "runner": 3, "compat": 3, "robots": 4, "render": 5,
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
    if level is None:  # mjxbal/__init__.py: mjxbal.make, through envs (imported when called)
        assert imports(path) <= {"envs"}
        return
    for other in imports(path) - {me, "__version__"}:
        other_level = 0 if other in INFRA else LAYER[other]
        if level == 0:
            assert other in INFRA, f"{path.name}: infrastructure imports {other}"
        else:
            assert other_level < level, f"{me} imports {other}"
        assert not (me in CLIS and other in CLIS), f"CLI {me} imports CLI {other}"


def _local_imports(path: pathlib.Path) -> set[pathlib.Path]:
    """The mjxbal modules `path` imports (as files)."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        names = []
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("mjxbal"):
            names = [node.module] + [f"{node.module}.{a.name}" for a in node.names]
        elif isinstance(node, ast.Import):
            names = [a.name for a in node.names if a.name.startswith("mjxbal")]
        for name in names:
            parts = name.split(".")[1:]
            if not parts:
                continue
            rel = pathlib.Path(*parts)
            for cand in (PACKAGE / rel.with_suffix(".py"), PACKAGE / rel / "__init__.py"):
                if cand.is_file() and cand != path:
                    found.add(cand)
    return found


def test_no_import_cycle():
    graph = {p: _local_imports(p) for p in MODULES}

    def reach(start):
        seen, todo = set(), [start]
        while todo:
            for nxt in graph.get(todo.pop(), ()):
                if nxt not in seen:
                    seen.add(nxt)
                    todo.append(nxt)
        return seen

    for p in MODULES:
        if p.name != "__init__.py":   # a package's face hands names on
            assert p not in reach(p), f"{p.relative_to(PACKAGE)} imports itself back"


def test_top_of_envs_is_robot_free():
    from mjxbal import registry

    top = {p.stem for p in (PACKAGE / "envs").glob("*.py")}
    assert top == {"__init__", "contract", "base", "push", "push_curriculum", "capture"}
    for robot in registry.ROBOTS:
        assert (PACKAGE / "envs" / robot / "__init__.py").is_file()
