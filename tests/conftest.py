"""Shared fixtures. Tests compare armlab against independent engines (Robotics Toolbox for Python,
Pinocchio, MuJoCo, SymPy); the helpers that translate armlab models for them live in tests/oracles/."""

from __future__ import annotations

import ast
import inspect
import re
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="session")
def root() -> Path:
    return ROOT


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20261214)


# ----------------------------------------------------------------------------------------------------
# markers for `make test-fast`: tests that drive another engine, a browser or a Dask cluster are marked
# from what their code (and the fixtures they use) refers to, so that no test file has to remember it.

_NEEDS = {
    "peers": re.compile(
        r"oracle|pinocchio|\bpin\.|\bimport pin\b|mujoco|\brtb\b|roboticstoolbox|crocoddyl|toppra"
    ),
    "browser": re.compile(r"playwright|chromium|headless"),
    "cluster": re.compile(r"LocalCluster|\bdask\b|DaskRunner|distributed|--dask"),
    # the whole demo, the whole report and figure-writing commands take seconds to tens of seconds
    "slow": re.compile(r"build_report\(|\"demo\"|'demo'|armlab demo|--plot\b"),
}
_module_peer_names: dict[str, dict[str, set[str]]] = {}


def _names_imported_from(module: Any) -> dict[str, set[str]]:
    """For each marker, the names a test module imports at its top from modules that need it."""
    key = module.__name__
    if key not in _module_peer_names:
        found: dict[str, set[str]] = {m: set() for m in _NEEDS}
        try:
            tree = ast.parse(inspect.getsource(module))
        except (OSError, TypeError, SyntaxError):
            tree = ast.Module(body=[], type_ignores=[])
        for node in tree.body:
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                source = node.module if isinstance(node, ast.ImportFrom) else ""
                for alias in node.names:
                    full = f"{source or ''}.{alias.name}"
                    for marker, pattern in _NEEDS.items():
                        if pattern.search(full):
                            found[marker].add((alias.asname or alias.name).split(".")[0])
        _module_peer_names[key] = found
    return _module_peer_names[key]


def _source(obj: Any) -> str:
    try:
        return inspect.getsource(obj)
    except (OSError, TypeError):
        return ""


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    for item in items:
        fn = getattr(item, "function", None)
        if fn is None:
            continue
        text = _source(fn)
        info = getattr(item, "_fixtureinfo", None)
        for defs in info.name2fixturedefs.values() if info else ():
            for d in defs:
                if "site-packages" not in (inspect.getsourcefile(d.func) or ""):
                    text += _source(d.func)
        callspec = getattr(item, "callspec", None)
        if callspec is not None:
            text += repr(callspec.params)
        imported = _names_imported_from(item.module)
        for marker, pattern in _NEEDS.items():
            names = imported[marker]
            if pattern.search(text) or any(re.search(rf"\b{re.escape(n)}\b", text) for n in names):
                item.add_marker(getattr(pytest.mark, marker))


@pytest.fixture(scope="session")
def dask_client() -> Any:
    """A Dask client on a local cluster of two worker processes of one thread each, shared by every
    test that compares a cluster's results with local ones (skipped without `distributed`)."""
    distributed = pytest.importorskip("distributed")
    with (
        distributed.LocalCluster(
            n_workers=2,
            processes=True,
            threads_per_worker=1,
            host="127.0.0.1",
            dashboard_address=None,
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        yield client
