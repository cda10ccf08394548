"""The packages import one way (README, "How it is built"): ``training.commands`` -> tools ->
experiments -> RL -> the shared helpers -> ``envs`` -> ``estimation``/``correction``, and no
module imports itself back through others (issue 23). Read from the source with ``ast``:
every import counts, the ones inside functions (a lazy import is still a dependency) and
the ones under ``TYPE_CHECKING`` alike."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("envs", "estimation", "correction", "training")

# higher imports lower, never the reverse; modules of one layer may import each other
LAYERS = {
    "estimation": 0,
    "correction": 0,
    "envs": 1,
    "training.common": 2,
    "training.rl": 3,
    "training.experiments": 4,
    "training.tools": 5,
    "training.commands": 6,
    "training.cli": 6,  # the dispatcher: imports the commands by name (importlib)
}


def _module_name(path: Path) -> str:
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _modules() -> dict[str, Path]:
    found = {}
    for package in PACKAGES:
        for path in (ROOT / package).rglob("*.py"):
            found[_module_name(path)] = path
    return found


def _imports(name: str, path: Path, known: set[str]) -> set[str]:
    """The project modules ``name`` imports (``from a.b import c`` counts ``a.b.c`` when that
    is a module, else ``a.b``)."""
    tree = ast.parse(path.read_text(), filename=str(path))
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    targets: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            targets.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*anchor, base] if base else anchor)
            for alias in node.names:
                full = f"{base}.{alias.name}"
                targets.add(full if full in known else base)
    return {t for t in targets if t in known and t != name}


def _layer(name: str) -> int | None:
    best = max((p for p in LAYERS if name == p or name.startswith(p + ".")), key=len, default=None)
    return None if best is None else LAYERS[best]


@pytest.fixture(scope="module")
def graph() -> dict[str, set[str]]:
    modules = _modules()
    known = set(modules)
    return {name: _imports(name, path, known) for name, path in modules.items()}


def test_the_import_reader_sees_lazy_and_relative_imports(graph: dict[str, set[str]]) -> None:
    assert "training.rl.callbacks" in graph["training.rl.ppo"]  # imported inside train()
    assert "training.tools.ins_stand.config" in graph["training.tools.ins_stand.trials"]
    assert "envs.walk_env" in graph["training.rl.ppo"]


def test_every_module_belongs_to_a_layer(graph: dict[str, set[str]]) -> None:
    loose = sorted(n for n in graph if _layer(n) is None and n != "training")
    assert loose == [], f"modules outside the layers of the design: {loose}"


def _upward(graph: dict[str, set[str]]) -> list[str]:
    return sorted(
        f"{source} -> {target}"
        for source, targets in graph.items()
        for target in targets
        if (a := _layer(source)) is not None and (b := _layer(target)) is not None and b > a
    )


def _circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Tarjan's strongly connected components of two or more modules."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    circles: list[list[str]] = []

    def visit(node: str) -> None:
        index[node] = low[node] = len(index)
        stack.append(node)
        on_stack.add(node)
        for target in sorted(graph.get(node, ())):
            if target not in index:
                visit(target)
                low[node] = min(low[node], low[target])
            elif target in on_stack:
                low[node] = min(low[node], index[target])
        if low[node] == index[node]:
            component = []
            while True:
                top = stack.pop()
                on_stack.discard(top)
                component.append(top)
                if top == node:
                    break
            if len(component) > 1:
                circles.append(sorted(component))

    for node in sorted(graph):
        if node not in index:
            visit(node)
    return circles


def test_imports_run_one_way(graph: dict[str, set[str]]) -> None:
    assert _upward(graph) == []


def test_no_import_circle(graph: dict[str, set[str]]) -> None:
    assert _circles(graph) == []


def test_a_planted_circle_and_an_upward_import_are_found() -> None:
    """The checks can fail: a made-up graph with a three-module circle, a module that
    imports itself through nothing else (not a circle), and an RL module reaching a tool."""
    fake = {
        "training.rl.a": {"training.rl.b"},
        "training.rl.b": {"training.rl.c", "training.tools.walk"},
        "training.rl.c": {"training.rl.a"},
        "training.rl.d": {"envs.walk_env"},
        "training.tools.walk": {"training.rl.d"},
    }
    assert _circles(fake) == [["training.rl.a", "training.rl.b", "training.rl.c"]]
    assert _upward(fake) == ["training.rl.b -> training.tools.walk"]
