"""The packages' imports run one way (issue 15): physics -> tasks -> agents -> training ->
evaluation, with no cycle among the modules."""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("envs", "agents", "training", "evaluation")
#: lower layers first: a module may import from its own layer and the ones before it
LAYERS = ("envs.physics", "envs", "agents", "training", "evaluation")


def modules() -> dict[str, Path]:
    out = {}
    for pkg in PACKAGES:
        for f in sorted((ROOT / pkg).rglob("*.py")):
            parts = f.relative_to(ROOT).with_suffix("").parts
            out[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = f
    return out


def imports(name: str, path: Path, known: dict[str, Path]) -> set[str]:
    """The project modules ``name`` imports, anywhere in it (lazy imports included).

    ``from pkg import sub`` counts as importing the module ``pkg.sub`` where it is one,
    else the package ``pkg``.
    """
    found = set()
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[:len(package.split(".")) - (node.level - 1)]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            targets = [f"{mod}.{a.name}" if f"{mod}.{a.name}" in known else mod
                       for a in node.names]
        else:
            continue
        found.update(t for t in targets if t in known and t != name)
    return found


def layer(name: str) -> int:
    """The layer of the longest prefix of ``name`` in :data:`LAYERS`."""
    matches = [p for p in LAYERS if name == p or name.startswith(p + ".")]
    return LAYERS.index(max(matches, key=len))


def graph() -> dict[str, set[str]]:
    known = modules()
    return {name: imports(name, path, known) for name, path in known.items()}


def cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(edges[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                found.append(sorted(comp))

    for v in sorted(edges):
        if v not in index:
            visit(v)
    return found


def test_no_module_imports_from_a_higher_layer():
    edges = graph()
    upward = sorted((a, b) for a, targets in edges.items() for b in targets
                    if layer(b) > layer(a))
    assert upward == []


def test_no_import_cycle():
    assert cycles(graph()) == []


def test_the_checks_see_what_they_should():
    """The graph is the real one: known edges are there, and a planted cycle is found."""
    edges = graph()
    assert "envs.physics.kernel" in edges["envs.physics.simulator"]
    assert "agents.rollout" in edges["training.train"]  # a lazy import inside a function
    assert "agents.rollout" in edges["evaluation.evaluate"]
    assert layer("envs.physics.kernel") == 0 and layer("envs.landing") == 1
    assert layer("evaluation.benchmark") == 4
    planted = {k: set(v) for k, v in edges.items()}
    planted["envs.physics.kernel"].add("envs.physics.simulator")
    assert ["envs.physics.kernel", "envs.physics.simulator"] in cycles(planted)


def test_the_test_tree_mirrors_the_package_tree():
    """A test module lives in the folder of what it tests: ``tests/<package path>/``; only
    the checks of the whole tree (this file) sit at the top."""
    tests = ROOT / "tests"
    packages = {p.relative_to(ROOT) for pkg in PACKAGES for p in [ROOT / pkg,
                *(ROOT / pkg).rglob("*")] if p.is_dir() and (p / "__init__.py").is_file()}
    folders = {f.parent.relative_to(tests) for f in tests.rglob("test_*.py")}
    assert Path(".") in folders and folders - {Path(".")} <= packages
    assert sorted(f.name for f in tests.glob("test_*.py")) == ["test_imports.py"]
    assert {Path(p) for p in PACKAGES} <= folders  # every package has its tests' folder
