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
