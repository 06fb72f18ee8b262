"""ClockOffsetFilter: jitter, drift, device clock steps."""

from __future__ import annotations

import numpy as np
import pytest

from navd.sources import ClockOffsetFilter


def _run(f, t_host, device_t):
    return [f.update(d, h) for d, h in zip(device_t, t_host, strict=True)]


def test_jitter_min_filtered():
    rng = np.random.default_rng(1)
    true_t = np.arange(0.0, 200.0, 0.125)
    latency = 0.002 + rng.exponential(0.01, true_t.size)
    f = ClockOffsetFilter()
    _run(f, true_t + latency, true_t - 1.7e9)  # device in Unix time, host monotonic
    assert f.offset_s == pytest.approx(1.7e9, abs=0.004)
    assert f.outliers == 0


@pytest.mark.parametrize("ppm", [-80.0, 50.0])
def test_tracks_drift(ppm):
    rng = np.random.default_rng(2)
    t = np.arange(0.0, 3000.0, 0.125)
    device_t = t * (1 + ppm * 1e-6) + 42.0
    host = t + 0.003 + rng.exponential(0.005, t.size)
    f = ClockOffsetFilter()
    errs = []
    for d, h, tt in zip(device_t, host, t, strict=True):
        f.update(d, h)
        errs.append(f.to_host(d) - tt)
    assert np.max(np.abs(errs[100:])) < 0.02


def test_step_reconverges_and_glitch_is_ignored():
    t = np.arange(0.0, 100.0, 0.1)
    device_t = t + 5.0
    device_t[t >= 50.0] += 30.0  # device clock set forward by 30 s
    device_t[100] += 1000.0  # one corrupt timestamp
    f = ClockOffsetFilter()
    out = _run(f, t + 0.01, device_t)
    assert out[100] is None  # glitch rejected
    assert out[101] == pytest.approx(-4.99, abs=1e-6)
    i = int(np.searchsorted(t, 50.0))
    assert out[i] is None
    assert out[i + 1] is None
    assert out[i + 2] == pytest.approx(-34.99, abs=1e-6)  # confirmed: re-converged
    assert f.steps == 1
    assert f.to_host(device_t[-1]) == pytest.approx(t[-1] + 0.01, abs=1e-6)


def test_to_host_before_update_is_misuse():
    with pytest.raises(ValueError, match="before any update"):
        ClockOffsetFilter().to_host(1.0)
