"""Checks the layout rules of the Python package that the import linter cannot (make lint).

- No module below the CLI imports the package root (``import armlab`` or ``from armlab import NAME``
  for a NAME that is not a module): the root re-exports everything, so such an import hides an
  upward import from the layer contract in pyproject.toml. ``from armlab import _core`` (the compiled
  core) and imports of submodules are fine.
- No module over 600 lines and no function over 80 lines, unless the module (in its first 40 lines) or
  the function (in its first 5 lines) has a comment ``# one piece: <why>``.

Run: ``python tools/check_layout.py`` (exit 1 and one line per breach).
"""

from __future__ import annotations

import ast
import sys
from pathlib import Path

PKG = Path(__file__).resolve().parents[1] / "python" / "armlab"
MAX_MODULE = 600
MAX_FUNCTION = 80
MARK = "# one piece:"


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(PKG.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _is_module(name: str) -> bool:
    base = PKG.joinpath(*name.split(".")[1:])
    return (
        base.with_suffix(".py").exists()
        or (base / "__init__.py").exists()
        or name == "armlab._core"
    )


def root_imports(abspath: Path, path: Path, tree: ast.AST) -> list[str]:
    """Imports of the package root from a module below the CLI."""
    mod = _module_name(abspath)
    if mod == "armlab" or mod.startswith("armlab.cli"):
        return []
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                if a.name == "armlab":
                    out.append(
                        f"{path}:{node.lineno}: 'import armlab' (import the module you need)"
                    )
        elif isinstance(node, ast.ImportFrom) and node.module == "armlab" and node.level == 0:
            for a in node.names:
                if not _is_module(f"armlab.{a.name}"):
                    out.append(
                        f"{path}:{node.lineno}: 'from armlab import {a.name}' (import it from its module)"
                    )
    return out


def sizes(path: Path, text: str, tree: ast.AST) -> list[str]:
    """Modules and functions over the size limits without a stated reason."""
    lines = text.splitlines()
    out = []
    if len(lines) > MAX_MODULE and not any(MARK in ln for ln in lines[:40]):
        out.append(f"{path}: {len(lines)} lines (at most {MAX_MODULE}, or say why at its top)")
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            n = node.end_lineno - node.lineno + 1
            head = lines[node.lineno - 1 : node.lineno + 4]
            if (
                node.body
                and isinstance(node.body[0], ast.Expr)
                and isinstance(getattr(node.body[0], "value", None), ast.Constant)
            ):
                head += lines[node.body[0].end_lineno : node.body[0].end_lineno + 3]
            if n > MAX_FUNCTION and not any(MARK in ln for ln in head):
                out.append(
                    f"{path}:{node.lineno}: function {node.name} has {n} lines (at most "
                    f"{MAX_FUNCTION}, or say why at its top)"
                )
    return out


def check() -> list[str]:
    """Every breach in the package, one line each."""
    out = []
    for path in sorted(PKG.rglob("*.py")):
        text = path.read_text()
        rel = path.relative_to(PKG.parents[1])
        try:
            tree = ast.parse(text, str(path))
        except SyntaxError as e:
            out.append(f"{rel}:{e.lineno}: does not parse: {e.msg}")
            continue
        out += root_imports(path, rel, tree) + sizes(rel, text, tree)
    return out


if __name__ == "__main__":
    problems = check()
    for p in problems:
        print(p)
    sys.exit(1 if problems else 0)
