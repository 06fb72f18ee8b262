"""Shared simulated runs (module-scoped: simulating costs a fraction of a second each)."""

from __future__ import annotations

import pytest

from navd.sim import SimResult, load_scenario, simulate


@pytest.fixture(scope="session")
def relay_run() -> SimResult:
    """A 20-minute rectangle run in the paper's relay mode."""
    return simulate(load_scenario("rectangle", {"duration_s": 1200}), seed=11)


@pytest.fixture(scope="session")
def reverse_run() -> SimResult:
    """A 20-minute lawnmower run in reverse mode."""
    return simulate(load_scenario("lawnmower", {"duration_s": 1200, "usbl.mode": "reverse"}),
                    seed=12)
