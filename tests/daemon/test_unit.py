"""systemd/navd.service: it verifies, and its exposure stays <= 4.0.

``systemd-analyze verify`` insists that ExecStart names an existing executable, so
the unit is checked from a copy whose ExecStart points at this test's Python; every
other line is the shipped file unchanged.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

UNIT = Path(__file__).resolve().parents[2] / "systemd" / "navd.service"
MAX_EXPOSURE = 4.0

pytestmark = pytest.mark.skipif(shutil.which("systemd-analyze") is None,
                                reason="systemd-analyze not installed (apt-get install systemd)")


def _settings() -> dict[str, list[str]]:
    out: dict[str, list[str]] = {}
    for line in UNIT.read_text().splitlines():
        if "=" in line and not line.lstrip().startswith(("#", ";", "[")):
            key, _, value = line.partition("=")
            out.setdefault(key.strip(), []).append(value.strip())
    return out


@pytest.fixture
def unit_copy(tmp_path: Path) -> Path:
    text = UNIT.read_text()
    assert re.search(r"^ExecStart=/usr/local/bin/navd run --config /etc/navd/navd.yaml$",
                     text, re.M)
    text = re.sub(r"^ExecStart=\S+", f"ExecStart={sys.executable} -m navd", text, flags=re.M)
    path = tmp_path / "navd.service"
    path.write_text(text)
    return path


def _analyze(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(["systemd-analyze", *args], capture_output=True, text=True,
                          timeout=60, check=False)


def test_unit_verifies(unit_copy: Path) -> None:
    r = _analyze("verify", str(unit_copy))
    assert r.returncode == 0, r.stderr
    complaints = [ln for ln in r.stderr.splitlines() if "navd.service" in ln]
    assert complaints == [], r.stderr


def test_unit_exposure(unit_copy: Path) -> None:
    # --threshold is on systemd's internal 0-100 scale (the printed level times ten).
    r = _analyze("security", "--offline=yes", f"--threshold={round(MAX_EXPOSURE * 10)}",
                 str(unit_copy))
    m = re.search(r"Overall exposure level for navd\.service: (\d+\.\d+)", r.stdout)
    assert m, r.stdout + r.stderr
    exposure = float(m.group(1))
    print(f"systemd-analyze security exposure: {exposure}")
    assert exposure <= MAX_EXPOSURE
    assert r.returncode == 0, r.stdout[-2000:]


def test_unit_has_the_required_settings() -> None:
    s = _settings()
    expected = {
        "Type": "notify", "NotifyAccess": "main", "Restart": "on-failure", "User": "navd",
        "SupplementaryGroups": "dialout", "StateDirectory": "navd", "ProtectSystem": "strict",
        "ProtectHome": "yes", "PrivateTmp": "yes", "NoNewPrivileges": "yes",
        "CapabilityBoundingSet": "", "RestrictAddressFamilies": "AF_UNIX AF_INET AF_INET6",
        "MemoryDenyWriteExecute": "yes", "LockPersonality": "yes", "DevicePolicy": "closed",
        "ProtectKernelTunables": "yes", "ProtectKernelModules": "yes",
        "ProtectControlGroups": "yes", "RestrictNamespaces": "yes", "RestrictRealtime": "yes",
    }
    for key, value in expected.items():
        assert value in s.get(key, []), key
    assert "@system-service" in s["SystemCallFilter"]
    assert s["WatchdogSec"]
    assert s["RestartSec"]
    assert any("ttyUSB" in d for d in s["DeviceAllow"])
    assert "PrivateDevices" not in s  # it would hide /dev/tty*
    assert "2" in s["RestartPreventExitStatus"]  # config errors exit 2: do not loop
