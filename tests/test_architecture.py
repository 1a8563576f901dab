"""The layout rules of docs/architecture.md hold: the layer contracts of pyproject.toml (import-linter)
and the checks of tools/check_layout.py (no import of the package root below the CLI, module and
function sizes). `make lint` runs the same checks."""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _check_layout():
    spec = importlib.util.spec_from_file_location(
        "check_layout", ROOT / "tools" / "check_layout.py"
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_layout_rules_hold():
    assert _check_layout().check() == []


def test_a_breach_is_reported(tmp_path):
    """The checker finds what it is for: a root import below the CLI and an over-long function."""
    layout = _check_layout()
    body = "\n".join(f"    x{i} = {i}" for i in range(90))
    text = f"import armlab\n\n\ndef long():\n{body}\n"
    import ast

    path = layout.PKG / "sim" / "example.py"
    assert layout.root_imports(path, Path("sim/example.py"), ast.parse(text))
    assert layout.sizes(Path("sim/example.py"), text, ast.parse(text))
    marked = text.replace("def long():\n", "def long():\n    # one piece: a table\n")
    assert not layout.sizes(Path("sim/example.py"), marked, ast.parse(marked))


def test_layers_import_only_downward():
    """import-linter (a dev dependency, installed by make build) keeps every contract."""
    exe = Path(sys.executable).parent / "lint-imports"
    done = subprocess.run([str(exe), "--no-logo"], cwd=ROOT, capture_output=True, text=True)
    assert done.returncode == 0, done.stdout[-3000:]
