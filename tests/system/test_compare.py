"""The paired A/B comparison behind ``tools/ab_cpu.py``."""

from __future__ import annotations

import math
import statistics

import pytest

from navd.bench.compare import Run, compare, format_comparison, summarize, t95


def _run(cpu: float, floor: float | None = 1.0) -> Run:
    return Run(cpu, floor, 21.0, 46.0)


def test_summary_interval_is_students_t_about_the_mean() -> None:
    values = [3.1, 3.5, 3.3, 3.9, 3.6]
    s = summarize(values)
    half = 2.776 * statistics.stdev(values) / math.sqrt(5)  # t(4) = 2.776
    assert s.mean == pytest.approx(3.48)
    assert (s.low, s.high) == pytest.approx((3.48 - half, 3.48 + half))
    assert (s.minimum, s.maximum) == (3.1, 3.9)


def test_one_value_has_no_interval_and_none_is_an_error() -> None:
    s = summarize([2.0])
    assert s.mean == 2.0
    assert math.isnan(s.low)
    assert math.isnan(s.high)
    with pytest.raises(ValueError, match="nothing"):
        summarize([])


def test_t_quantiles_fall_towards_the_normal_one() -> None:
    assert t95(1) == pytest.approx(12.706)
    assert t95(7) == pytest.approx(2.365)
    assert t95(30) == pytest.approx(2.042)
    assert t95(200) == pytest.approx(1.96)
    with pytest.raises(ValueError, match="degree"):
        t95(0)


def test_a_consistent_drop_is_shown_and_noise_alone_is_not() -> None:
    lower = compare([(_run(a), _run(a - 0.3 + e)) for a, e in
                     [(3.8, 0.02), (3.5, -0.03), (4.1, 0.01), (3.6, 0.0), (3.9, -0.02)]])
    assert lower.diff.mean == pytest.approx(-0.304)
    assert lower.diff.high < 0
    assert lower.b_lower == 5
    assert lower.verdict.startswith("B is lower")
    noise = compare([(_run(3.8), _run(3.6)), (_run(3.5), _run(3.9)), (_run(3.7), _run(3.6)),
                     (_run(3.6), _run(3.8))])
    assert noise.diff.low < 0 < noise.diff.high
    assert noise.verdict.startswith("no difference")
    higher = compare([(_run(3.0), _run(3.5)), (_run(3.1), _run(3.5)), (_run(3.2), _run(3.8))])
    assert higher.verdict.startswith("B is higher")


def test_the_floor_normalised_difference_uses_only_pairs_with_floors() -> None:
    c = compare([(_run(4.0, 1.0), _run(3.6, 0.9)), (_run(3.0, 0.75), _run(3.2, 0.8)),
                 (_run(3.5, None), _run(3.0, 0.8))])
    assert c.per_floor_diff is not None
    assert c.per_floor_diff.n == 2
    assert c.per_floor_diff.mean == pytest.approx(0.0)  # 4.0 -> 4.0 twice
    assert compare([(_run(3.0, None), _run(3.1, None))]).per_floor_diff is None


def test_a_run_is_read_from_the_bench_report() -> None:
    report = {"targets": {"cpu_percent": {"value": 3.66, "limit": 3.0},
                          "latency_p99_ms": {"value": 21.3}, "vmrss_mb": {"value": 46.7}},
              "daemon": {"idle_loop_cpu_percent": 0.87}}
    r = Run.from_report(report)
    assert r == Run(3.66, 0.87, 21.3, 46.7)
    assert r.per_floor == pytest.approx(3.66 / 0.87)
    report["targets"]["cpu_percent"]["value"] = None
    with pytest.raises(ValueError, match="no CPU"):
        Run.from_report(report)


def test_the_text_names_both_arms_and_the_verdict() -> None:
    text = format_comparison(compare([(_run(3.8), _run(3.5)), (_run(3.6), _run(3.4))]),
                             "A (abc123)", "B (working tree)")
    assert "A (abc123): CPU mean 3.70 %" in text
    assert "B (working tree): CPU mean 3.45 %" in text
    assert "B lower in 2 of 2" in text
    assert text.splitlines()[-1].startswith("verdict: ")
