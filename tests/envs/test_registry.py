"""The one table of environment ids (envs.registry) and who reads it."""

from __future__ import annotations

import ast
from pathlib import Path

import gymnasium
import pytest

import envs
from envs import registry

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ("envs", "agents", "training", "evaluation")


def test_every_id_is_registered_with_its_entry_points():
    assert registry.ENV_IDS == ("MagLaunch/Landing-v0", "MagLaunch/Landing-v1",
                                "MagLaunch/Takeoff-v0")
    assert registry.LANDING_IDS == registry.ENV_IDS[:2]
    for s in registry.SPECS:
        spec = gymnasium.registry[s.id]
        assert (spec.entry_point, spec.vector_entry_point) == (s.entry_point,
                                                               s.vector_entry_point)
        assert envs.ENTRY_POINTS[s.id] == (s.entry_point, s.vector_entry_point)
        assert registry.env_spec(s.id) is s
    with pytest.raises(ValueError, match=r"env_id = 'MagLaunch/Landing-v9' is not allowed"):
        registry.env_spec("MagLaunch/Landing-v9")


def _docstrings(tree: ast.AST) -> set[int]:
    ids = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef):
            body = node.body
            if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
                ids.add(id(body[0].value))
    return ids


def test_no_package_module_spells_an_env_id_but_the_registry():
    found = []
    for pkg in PACKAGES:
        for path in sorted((ROOT / pkg).rglob("*.py")):
            if path == ROOT / "envs" / "registry.py":
                continue
            tree = ast.parse(path.read_text())
            docs = _docstrings(tree)
            for node in ast.walk(tree):
                if isinstance(node, ast.Constant) and isinstance(node.value, str) and \
                        "MagLaunch/" in node.value and id(node) not in docs:
                    found.append(f"{path.relative_to(ROOT)}:{node.lineno}: {node.value!r}")
    assert not found, "env ids outside envs/registry.py:\n" + "\n".join(found)
