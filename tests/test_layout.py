"""The package's shape: modules ≤ 400 lines, functions ≤ 60, no private imports across
modules, and no reference to anything outside the repository."""

from __future__ import annotations

import ast
import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "gtctlc"
SOURCES = sorted(PACKAGE.rglob("*.py"))
MAX_MODULE_LINES = 400
MAX_FUNCTION_LINES = 60


def _rel(path: Path) -> str:
    return path.relative_to(PACKAGE).as_posix()


@pytest.mark.parametrize("path", SOURCES, ids=_rel)
def test_module_and_function_sizes(path):
    text = path.read_text(encoding="utf-8")
    assert len(text.splitlines()) <= MAX_MODULE_LINES
    for node in ast.walk(ast.parse(text)):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            start = min([d.lineno for d in node.decorator_list] + [node.lineno])
            length = node.end_lineno - start + 1
            assert length <= MAX_FUNCTION_LINES, f"{node.name}: {length} lines"


@pytest.mark.parametrize("path", SOURCES, ids=_rel)
def test_no_module_imports_another_modules_private_names(path):
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("gtctlc"):
            private = [a.name for a in node.names
                       if a.name.startswith("_") and not a.name.endswith("__")]
            assert not private, f"from {node.module} import {private}"


def _repository_files():
    """The repository's own files (tracked, or new and not ignored by .gitignore: a local
    mutants/ or .venv/ is not the repository's), of the kinds that could cite a path."""
    listed = subprocess.run(["git", "ls-files", "--cached", "--others", "--exclude-standard",
                             "-z"], cwd=ROOT, capture_output=True, text=True, check=True)
    for name in sorted(set(listed.stdout.split("\0")) - {""}):
        path = ROOT / name
        parts = path.relative_to(ROOT).parts
        if path.is_file() and not any(p.startswith(".") or p.endswith(".egg-info")
                                      for p in parts) and \
                path.suffix in {".py", ".md", ".toml", ".urdf", ".ipynb", ".cfg", ""}:
            yield path


def test_nothing_points_outside_the_repository():
    outside = re.compile(r"(/work/|/home/|/Users/|\.\./shared|seed/0)")
    for path in _repository_files():
        if path == Path(__file__):
            continue
        text = path.read_text(encoding="utf-8", errors="replace")
        assert not outside.search(text), f"{path.relative_to(ROOT)}: {outside.search(text)}"


def test_the_design_document_is_here_and_cited_sections_exist():
    """A section that a file cites from DESIGN.md is a heading of DESIGN.md, the map, or
    of a docs/ page (where DESIGN.md's sections moved, issue 30)."""
    pages = [ROOT / "DESIGN.md", *sorted((ROOT / "docs").rglob("*.md"))]
    headings = {h for page in pages if "_build" not in page.parts
                for h in re.findall(r"^#+ (.+)$", page.read_text(encoding="utf-8"), flags=re.M)}
    for path in _repository_files():
        if path.name == "DESIGN.md":
            continue
        for cited in re.findall(r'DESIGN\.md[,:]? (?:section )?[("“]([^")”]+)[")”]',
                                path.read_text(encoding="utf-8", errors="replace")):
            assert cited in headings, f"{path.relative_to(ROOT)} cites DESIGN.md {cited!r}"


# ---------------------------------------------------------------------- import graph
#: Package edges left to another branch: config/reader and config/schema import
#: gains/rules while gains/design imports analysis/, which reads config/ (the package
#: cycle config → gains → analysis → config). H25f (branch i25f) removes config → gains;
#: the lead drops this exception when merging it.
KNOWN_PACKAGE_EDGES: set[tuple[str, str]] = set()


def _module_names(package: Path) -> dict[str, Path]:
    """Dotted module name → file, for every module of the package under ``package``."""
    out = {}
    for path in sorted(package.rglob("*.py")):
        parts = list(path.relative_to(package.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or \
        (isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def _runtime_imports(tree: ast.AST, name: str, is_package: bool,
                     modules: dict[str, Path]) -> set[str]:
    """The ``modules`` a module imports when it runs (at its top or inside its functions),
    without those under ``if TYPE_CHECKING:``: ``import a.b`` names a.b, ``from a import
    b`` the module a.b if there is one, else a (relative imports resolved)."""
    found: set[str] = set()

    def visit(node: ast.AST) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.If) and _is_type_checking(child.test):
                for other in child.orelse:
                    visit_one(other)
                continue
            visit_one(child)

    def visit_one(node: ast.AST) -> None:
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names if a.name in modules)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                here = name.split(".") if is_package else name.split(".")[:-1]
                here = here[:len(here) - node.level + 1]
                base = ".".join(here + ([node.module] if node.module else []))
            for a in node.names:
                target = f"{base}.{a.name}" if f"{base}.{a.name}" in modules else base
                if target in modules:
                    found.add(target)
        visit(node)

    visit(tree)
    return found - {name}


def import_graph(package: Path) -> dict[str, set[str]]:
    """Module → the package's modules it imports at run time (:func:`_runtime_imports`)."""
    modules = _module_names(package)
    return {name: _runtime_imports(ast.parse(path.read_text(encoding="utf-8")), name,
                                   path.name == "__init__.py", modules)
            for name, path in modules.items()}


def package_graph(graph: dict[str, set[str]]) -> dict[str, set[str]]:
    """The same imports between the package's sub-packages (a top-level module is its own)."""
    def of(module: str) -> str:
        parts = module.split(".")
        return parts[1] if len(parts) > 1 else parts[0]

    out: dict[str, set[str]] = {}
    for source, targets in graph.items():
        out.setdefault(of(source), set()).update(of(t) for t in targets if of(t) != of(source))
    return out


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one node (Tarjan), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def connect(node: str) -> None:
        index[node] = low[node] = len(index)
        stack.append(node)
        on_stack.add(node)
        for nxt in sorted(graph.get(node, ())):
            if nxt not in index:
                connect(nxt)
                low[node] = min(low[node], low[nxt])
            elif nxt in on_stack:
                low[node] = min(low[node], index[nxt])
        if low[node] == index[node]:
            component = []
            while True:
                top = stack.pop()
                on_stack.discard(top)
                component.append(top)
                if top == node:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for node in sorted(graph):
        if node not in index:
            connect(node)
    return sorted(found)


def test_no_module_import_cycle():
    """Run-time imports (not those under ``if TYPE_CHECKING:``) form no circle."""
    assert cycles(import_graph(PACKAGE)) == []


def test_no_package_import_cycle():
    """No two sub-packages import each other, directly or around a circle (but the known
    edges left to another branch, :data:`KNOWN_PACKAGE_EDGES`)."""
    packages = package_graph(import_graph(PACKAGE))
    for source, target in KNOWN_PACKAGE_EDGES:
        packages.get(source, set()).discard(target)
    assert cycles(packages) == []


def _write(root: Path, files: dict[str, str]) -> Path:
    for rel, text in files.items():
        path = root / "gtctlc" / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")
    return root / "gtctlc"


def test_the_import_graph_sees_runtime_imports_and_skips_type_checking_ones(tmp_path):
    """A toy package: a ↔ b at run time (one of them inside a function) is a module and a
    package cycle; c → d under ``if TYPE_CHECKING:`` (and d → c) is none; relative imports
    and ``from package import module`` resolve to the module."""
    package = _write(tmp_path, {
        "__init__.py": "",
        "p/__init__.py": "",
        "p/a.py": "from gtctlc.q.b import thing\n",
        "q/__init__.py": "",
        "q/b.py": "def f():\n    from ..p import a\n",
        "r/__init__.py": "",
        "r/c.py": "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n"
                  "    from gtctlc.s import d\nelse:\n    import os\n",
        "s/__init__.py": "",
        "s/d.py": "import gtctlc.r.c\n",
    })
    graph = import_graph(package)
    assert graph["gtctlc.p.a"] == {"gtctlc.q.b"}
    assert graph["gtctlc.q.b"] == {"gtctlc.p.a"}
    assert graph["gtctlc.r.c"] == set()
    assert graph["gtctlc.s.d"] == {"gtctlc.r.c"}
    assert cycles(graph) == [["gtctlc.p.a", "gtctlc.q.b"]]
    assert cycles(package_graph(graph)) == [["p", "q"]]
