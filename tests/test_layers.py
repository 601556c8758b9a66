"""The package's layers point one way (docs/design.md "Layout"): the contract in
pyproject.toml ``[tool.importlinter]`` holds, it catches a physics module that imports a
controller, and no module imports itself through others (function-level imports count)."""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

import grimp
from importlinter.cli import lint_imports

import pushlab

PACKAGE_DIR = Path(pushlab.__file__).parent
ROOT = PACKAGE_DIR.parent


def _lint(monkeypatch, root: Path = ROOT) -> int:
    monkeypatch.chdir(root)
    return lint_imports(config_filename=str(ROOT / "pyproject.toml"), no_cache=True)


def test_the_layer_contract_holds(monkeypatch) -> None:
    assert _lint(monkeypatch) == 0


def test_the_contract_fails_when_the_physics_layer_imports_a_controller(tmp_path, monkeypatch) -> None:
    """On a copy of the package (the tree under test stays untouched) with a test-only
    module in ``pushlab/sim`` that imports a controller."""
    copy = tmp_path / "pushlab"
    shutil.copytree(PACKAGE_DIR, copy, ignore=shutil.ignore_patterns("__pycache__"))
    monkeypatch.syspath_prepend(str(tmp_path))
    for name in [m for m in sys.modules if m == "pushlab" or m.startswith("pushlab.")]:
        monkeypatch.delitem(sys.modules, name)
    assert _lint(monkeypatch, tmp_path) == 0  # the copy keeps the contract ...
    (copy / "sim" / "_layer_probe.py").write_text("import pushlab.control.ankle  # noqa: F401\n")
    assert _lint(monkeypatch, tmp_path) != 0  # ... until the probe breaks it


def _cycles(graph: grimp.ImportGraph) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in graph.find_modules_directly_imported_by(v):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while (w := stack.pop()) != v:
                component.append(w)
            if component:
                out.append(sorted([v, *component]))

    for module in sorted(graph.modules):
        if module not in index:
            visit(module)
    return out


def test_no_import_cycles() -> None:
    assert _cycles(grimp.build_graph("pushlab", cache_dir=None)) == []


def test_the_cycle_finder_finds_a_cycle(tmp_path, monkeypatch) -> None:
    package = tmp_path / "cyclic"
    package.mkdir()
    (package / "__init__.py").write_text("")
    (package / "a.py").write_text("def f():\n    from cyclic import b  # noqa: F401\n")
    (package / "b.py").write_text("import cyclic.a  # noqa: F401\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    assert _cycles(grimp.build_graph("cyclic", cache_dir=None)) == [["cyclic.a", "cyclic.b"]]
