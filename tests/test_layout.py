"""The layout of src/phonglab: no import cycles between modules, no module over 600 lines, re-exports complete.

The import graph is read from the source (ast), not from a running interpreter: an edge is an ``import`` or
``from … import`` at module level (inside ``if``/``try`` too, but not under ``if TYPE_CHECKING:``), to the
module it names; imports inside functions are lazy and do not count. That ``import phonglab.io`` loads no
numba is tests/test_imports.py's.
"""

from __future__ import annotations

import ast
import importlib
from pathlib import Path

import pytest

SOURCE = Path(__file__).resolve().parents[1] / "src"
MAX_LINES = 600


def module_name(path: Path, root: Path) -> str:
    """The dotted name of the module in ``path`` under the source folder ``root``."""
    parts = path.relative_to(root).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def module_files(root: Path, package: str) -> dict[str, Path]:
    """Every module of ``package`` under ``root``, by dotted name."""
    return {module_name(path, root): path for path in sorted((root / package).rglob("*.py"))}


def _module_level(body: list[ast.stmt]) -> list[ast.Import | ast.ImportFrom]:
    """The import statements that run when a module is imported (not under ``if TYPE_CHECKING:``)."""
    found: list[ast.Import | ast.ImportFrom] = []
    for node in body:
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            found.append(node)
        elif isinstance(node, ast.If):
            if "TYPE_CHECKING" not in ast.unparse(node.test):
                found += _module_level(node.body) + _module_level(node.orelse)
        elif isinstance(node, ast.Try):
            for block in (node.body, *(h.body for h in node.handlers), node.orelse, node.finalbody):
                found += _module_level(block)
    return found


def _base(name: str, is_package: bool, node: ast.ImportFrom) -> str:
    """The absolute module a ``from`` import names, in module ``name``."""
    if not node.level:
        return node.module or ""
    package = name.split(".") if is_package else name.split(".")[:-1]
    anchor = package[: len(package) - node.level + 1]
    return ".".join(anchor + ([node.module] if node.module else []))


def import_graph(root: Path, package: str) -> dict[str, set[str]]:
    """``{module: modules of package it imports at module level}`` for every module of ``package``."""
    files = module_files(root, package)
    graph: dict[str, set[str]] = {}
    for name, path in files.items():
        targets: set[str] = set()
        for node in _module_level(ast.parse(path.read_text(encoding="utf-8")).body):
            if isinstance(node, ast.Import):
                targets |= {alias.name for alias in node.names}
                continue
            base = _base(name, path.name == "__init__.py", node)
            for alias in node.names:
                submodule = f"{base}.{alias.name}"
                targets.add(submodule if submodule in files else base)
        graph[name] = {t for t in targets if t in files and t != name}
    return graph


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One import cycle of ``graph`` as ``[a, b, …, a]``, or None."""
    state: dict[str, str] = {}
    stack: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = "open"
        stack.append(node)
        for target in sorted(graph[node]):
            if state.get(target) == "open":
                return stack[stack.index(target):] + [target]
            if target not in state and (cycle := visit(target)):
                return cycle
        state[node] = "done"
        stack.pop()
        return None

    for start in sorted(graph):
        if start not in state and (cycle := visit(start)):
            return cycle
    return None


class TestImportGraph:
    def test_no_cycles_between_modules(self):
        graph = import_graph(SOURCE, "phonglab")
        assert len(graph) > 50
        assert find_cycle(graph) is None

    def test_reads_module_level_imports_only(self, tmp_path):
        package = tmp_path / "pkg"
        (package / "sub").mkdir(parents=True)
        (package / "__init__.py").write_text("from . import a as _a\nfrom .b import *\n")
        (package / "a.py").write_text("from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from . import b\n"
                                      "def f():\n    from . import b\n")
        (package / "b.py").write_text("try:\n    from .sub.c import x\nexcept ImportError:\n    pass\n")
        (package / "sub" / "__init__.py").write_text("")
        (package / "sub" / "c.py").write_text("import pkg.a\nfrom .. import a\n")
        assert import_graph(tmp_path, "pkg") == {
            "pkg": {"pkg.a", "pkg.b"}, "pkg.a": set(), "pkg.b": {"pkg.sub.c"}, "pkg.sub": set(),
            "pkg.sub.c": {"pkg.a"}}

    def test_finds_a_cycle(self, tmp_path):
        package = tmp_path / "pkg"
        package.mkdir()
        (package / "__init__.py").write_text("")
        (package / "a.py").write_text("from .b import y\n")
        (package / "b.py").write_text("from . import c\n")
        (package / "c.py").write_text("from .a import x\n")
        assert find_cycle(import_graph(tmp_path, "pkg")) == ["pkg.a", "pkg.b", "pkg.c", "pkg.a"]


def test_no_module_over_600_lines():
    lengths = {name: len(path.read_text(encoding="utf-8").splitlines())
               for name, path in module_files(SOURCE, "phonglab").items()}
    assert {name: n for name, n in lengths.items() if n > MAX_LINES} == {}


PACKAGES = ["phonglab", "phonglab.model", "phonglab.shading", "phonglab.spectra", "phonglab.geometry",
            "phonglab.scene", "phonglab.display", "phonglab.io", "phonglab.batch", "phonglab.cli"]


@pytest.mark.parametrize("package", PACKAGES)
def test_every_exported_name_imports(package):
    module = importlib.import_module(package)
    assert len(module.__all__) == len(set(module.__all__))
    assert [name for name in module.__all__ if not hasattr(module, name)] == []


def test_lazy_tracing_names_are_those_of_trace():
    geometry = importlib.import_module("phonglab.geometry")
    trace = importlib.import_module("phonglab.geometry.trace")
    assert set(geometry._TRACE_NAMES) == set(trace.__all__)
