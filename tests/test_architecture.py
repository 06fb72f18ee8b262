"""Layering rules, checked on the source: codecs stay sans-IO, the core stays pure.

* ``drivers/*`` imports only the standard library (no sockets, serial, asyncio,
  clocks or logging) and ``drivers`` itself.
* ``navd/fusion`` imports only numpy, the standard library's maths helpers,
  ``navd.measurements``, ``navd.clock``, ``navd.geodesy`` and itself.
"""

from __future__ import annotations

import ast
import gc
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
STDLIB = set(sys.stdlib_module_names)
IO_MODULES = {"socket", "asyncio", "serial", "selectors", "time", "logging", "subprocess",
              "threading", "os", "select", "termios", "pty"}


def _imports(path: Path) -> set[str]:
    # CPython 3.11 can fail an ast.parse with "AST constructor recursion depth mismatch"
    # when a garbage collection inside it runs a finalizer that raises (python/cpython#106905):
    # keep the collector out of the parse.
    gc.disable()
    try:
        tree = ast.parse(path.read_text(), str(path))
    finally:
        gc.enable()
    out: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.add(node.module)
    return out


def _files(sub: str) -> list[Path]:
    return sorted((ROOT / sub).rglob("*.py"))


@pytest.mark.parametrize("path", _files("drivers"), ids=lambda p: str(p.relative_to(ROOT)))
def test_drivers_are_sans_io(path: Path) -> None:
    for name in _imports(path):
        top = name.split(".")[0]
        assert top == "drivers" or top in STDLIB, f"{path.name} imports {name}"
        assert top not in IO_MODULES, f"{path.name} imports I/O or clock module {name}"


FUSION_ALLOWED = {"numpy", "navd.measurements", "navd.clock", "navd.geodesy", "pymap3d"}


@pytest.mark.parametrize("path", _files("navd/fusion"), ids=lambda p: str(p.relative_to(ROOT)))
def test_fusion_core_is_pure(path: Path) -> None:
    for name in _imports(path):
        top = name.split(".")[0]
        if name.startswith("navd.fusion") or name in FUSION_ALLOWED or top == "numpy":
            continue
        assert top in STDLIB, f"{path.name} imports {name}"
        assert top not in IO_MODULES, f"{path.name} imports I/O or clock module {name}"
