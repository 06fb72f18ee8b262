"""Paired A/B comparison of bench runs, for judging a change to the daemon's CPU figure.

On this kind of virtual machine the CPU figure of the same code moves by about
±0.3 points of a core from one run to the next (and the machine's state drifts
over an afternoon), while most single changes are worth 0.1-0.2 points. A change
is therefore judged on **pairs**: one run of each version back to back, the order
alternating, many pairs. Reported are each arm's mean and range, the mean
paired difference B - A with its 95 % interval (Student's t), and the same for
the CPU figure divided by the floor measured beside each run (the bench's empty
asyncio loop on the same CPU, a concurrent control for the machine's state).

Pure: ``tools/ab_cpu.py`` runs the benches and feeds their JSON reports here.
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

#: two-sided 95 % quantiles of Student's t for 1..30 degrees of freedom
_T95 = (12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228,
        2.201, 2.179, 2.160, 2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086,
        2.080, 2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042)


def t95(df: int) -> float:
    """The two-sided 95 % quantile of Student's t with ``df`` degrees of freedom."""
    if df < 1:
        raise ValueError("at least one degree of freedom")
    return _T95[df - 1] if df <= len(_T95) else 1.96


@dataclass(frozen=True, slots=True)
class Run:
    """The figures of one bench run that a comparison uses."""

    cpu: float  #: daemon CPU, % of one core (the figure the target is judged on)
    floor: float | None  #: the empty loop's CPU beside it, % of one core
    latency_p99_ms: float | None
    rss_mb: float | None

    @classmethod
    def from_report(cls, report: dict[str, Any]) -> Run:
        """From ``navd bench --json``'s object (its ``targets`` and ``daemon`` parts)."""
        targets, daemon = report["targets"], report.get("daemon", {})
        cpu = targets["cpu_percent"]["value"]
        if cpu is None:
            raise ValueError("the report has no CPU figure")
        return cls(float(cpu), daemon.get("idle_loop_cpu_percent"),
                   targets.get("latency_p99_ms", {}).get("value"),
                   targets.get("vmrss_mb", {}).get("value"))

    @property
    def per_floor(self) -> float | None:
        """The CPU figure in units of the floor beside it."""
        return self.cpu / self.floor if self.floor else None


@dataclass(frozen=True, slots=True)
class Summary:
    """Mean, spread and 95 % interval of the mean of a few values."""

    n: int
    mean: float
    sd: float
    low: float  #: the 95 % interval of the mean (nan for one value)
    high: float
    minimum: float
    maximum: float

    def __str__(self) -> str:
        return (f"mean {self.mean:+.3f} (95 % interval {self.low:+.3f} to {self.high:+.3f}, "
                f"sd {self.sd:.3f}, n {self.n})")


def summarize(values: Sequence[float]) -> Summary:
    """The ``Summary`` of ``values`` (at least one)."""
    if not values:
        raise ValueError("nothing to summarize")
    n = len(values)
    mean = statistics.fmean(values)
    if n < 2:
        return Summary(n, mean, math.nan, math.nan, math.nan, values[0], values[0])
    sd = statistics.stdev(values)
    half = t95(n - 1) * sd / math.sqrt(n)
    return Summary(n, mean, sd, mean - half, mean + half, min(values), max(values))


@dataclass(frozen=True, slots=True)
class Comparison:
    """Arm A against arm B over paired runs."""

    a: Summary  #: arm A's CPU figures
    b: Summary  #: arm B's
    diff: Summary  #: B - A, pair by pair
    per_floor_diff: Summary | None  #: B/floor - A/floor, pair by pair (pairs with floors)
    b_lower: int  #: pairs in which B's figure was the lower

    @property
    def verdict(self) -> str:
        """What the interval of the paired difference says."""
        if self.diff.n < 2:
            return "one pair: no interval"
        if self.diff.high < 0:
            return "B is lower (the whole 95 % interval is below zero)"
        if self.diff.low > 0:
            return "B is higher (the whole 95 % interval is above zero)"
        return "no difference shown (the 95 % interval spans zero)"


def compare(pairs: Sequence[tuple[Run, Run]]) -> Comparison:
    """Compare arm A (first of each pair) with arm B."""
    if not pairs:
        raise ValueError("no pairs")
    ratios = [(b.per_floor - a.per_floor) for a, b in pairs  # type: ignore[operator]
              if a.per_floor is not None and b.per_floor is not None]
    return Comparison(
        a=summarize([a.cpu for a, _ in pairs]), b=summarize([b.cpu for _, b in pairs]),
        diff=summarize([b.cpu - a.cpu for a, b in pairs]),
        per_floor_diff=summarize(ratios) if ratios else None,
        b_lower=sum(b.cpu < a.cpu for a, b in pairs))


def format_comparison(c: Comparison, label_a: str = "A", label_b: str = "B") -> str:
    """The comparison as a few lines of text."""
    lines = [
        f"{label_a}: CPU mean {c.a.mean:.2f} % (range {c.a.minimum:.2f}-{c.a.maximum:.2f})",
        f"{label_b}: CPU mean {c.b.mean:.2f} % (range {c.b.minimum:.2f}-{c.b.maximum:.2f})",
        f"B - A, pair by pair: {c.diff} points; B lower in {c.b_lower} of {c.diff.n}",
    ]
    if c.per_floor_diff is not None:
        lines.append(f"B - A in units of the floor beside each run: {c.per_floor_diff}")
    lines.append(f"verdict: {c.verdict}")
    return "\n".join(lines)
