"""``tools/pick-python``: the interpreter the Makefile builds ``.venv`` on."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[2] / "tools" / "pick-python"


def _pick(*candidates: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(["sh", str(SCRIPT), *candidates], capture_output=True, text=True,
                          check=False, timeout=60)


def _fake(tmp_path: Path, name: str, version: str) -> str:
    """A "python" that answers the script's check as that version would."""
    path = tmp_path / name
    major, minor = version.split(".")
    path.write_text(f"#!/bin/sh\nexec {sys.executable} -c "
                    f"'import sys; sys.exit(({major}, {minor}) < (3, 11))'\n")
    path.chmod(0o755)
    return str(path)


def test_the_first_usable_candidate_wins(tmp_path: Path) -> None:
    old = _fake(tmp_path, "python3.9", "3.9")
    new = _fake(tmp_path, "python3.12", "3.12")
    p = _pick(str(tmp_path / "absent"), old, new, sys.executable)
    assert p.returncode == 0
    assert p.stdout.strip() == new


def test_no_usable_candidate_is_an_error_that_says_what_to_install(tmp_path: Path) -> None:
    p = _pick(str(tmp_path / "absent"), _fake(tmp_path, "python3.10", "3.10"))
    assert p.returncode == 1
    assert p.stdout == ""
    assert "python3-venv" in p.stderr


def test_the_default_is_an_interpreter_that_can_build_the_venv() -> None:
    p = _pick()
    assert p.returncode == 0, p.stderr
    chosen = p.stdout.strip()
    check = subprocess.run([chosen, "-c", "import sys, venv, ensurepip; "
                            "print(sys.version_info >= (3, 11))"],
                           capture_output=True, text=True, check=True, timeout=60)
    assert check.stdout.strip() == "True"


@pytest.mark.skipif(_pick("/usr/bin/python3").returncode != 0,
                    reason="no distribution python3 with venv here")
def test_the_distribution_interpreter_comes_first() -> None:
    assert _pick().stdout.strip() == "/usr/bin/python3"
