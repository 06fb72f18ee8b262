"""Run the paper's lake trials in simulation and print the results table.

For each scenario and seed: ``navd simulate``, ``navd replay`` in both modes,
``navd evaluate --json``; then one Markdown table (solution, DVL-only dead
reckoning and raw USBL baselines) and the enhanced-mode targets checked. The
error figures cover the epochs with a position; the time to the first position
and the position coverage say how much of the run that is (``enhanced`` reports
none until its start-up consensus and alignment).

    .venv/bin/python tools/trials.py [--scenarios rectangle lawnmower] [--seeds 1 2 3]
        [--dir /tmp/navd-trials] [--set KEY=VALUE ...] [--json]
"""

from __future__ import annotations

import argparse
import contextlib
import hashlib
import io
import json
import sys
from pathlib import Path
from statistics import mean

from navd.cli import main as navd


def _evaluate(nav: Path, truth: Path) -> dict:
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        rc = navd(["evaluate", str(nav), str(truth), "--json"])
    if rc:
        sys.exit(f"evaluate failed on {nav}")
    return json.loads(buf.getvalue())


def run_one(scenario: str, seed: int, root: Path, sets: list[str]) -> dict:
    """Simulate, replay both modes, evaluate; cached per scenario/seed/settings."""
    tag = "-".join(s.replace("=", "_").replace(".", "_") for s in sets)
    name = f"{Path(scenario).name}-s{seed}{'-' + tag if tag else ''}"
    if len(name.encode()) > 200:  # a file name has at most 255 bytes: shorten, keep it unique
        name = f"{name[:150]}-{hashlib.sha1(name.encode()).hexdigest()[:12]}"
    out = root / name
    log = out / "raw.navdlog"
    if not log.is_file():
        argv = ["simulate", "--scenario", scenario, "--seed", str(seed), "--out", str(out),
                "--quiet"]
        for s in sets:
            argv += ["--set", s]
        if navd(argv):
            sys.exit(f"simulate failed: {argv}")
    res = {}
    for mode in ("paper", "enhanced"):
        nav = out / f"{mode}.nav.csv"
        if navd(["replay", str(log), "--mode", mode, "--out", str(nav), "--quiet"]):
            sys.exit(f"replay failed: {log} {mode}")
        res[mode] = _evaluate(nav, out / "truth.csv")
    return res


ROWS = (("mean position error (m)", "mean_position_error_m"),
        ("max position error (m)", "max_position_error_m"),
        ("mean velocity error (m/s)", "mean_velocity_error_mps"),
        ("mean yaw error (deg)", "mean_yaw_error_deg"),
        ("end-point deviation (m)", "final_position_error_m"),
        ("time to first position (s)", "first_position_s"),
        ("position coverage (%)", "position_coverage"))


def _fmt(x: float | None, key: str) -> str:
    if x is None:
        return "-"
    if key == "position_coverage":
        return f"{100 * x:.2f}"
    if key == "first_position_s":
        return f"{x:.1f}"
    return f"{x:.3f}" if "velocity" in key else f"{x:.2f}"


def _pick(run: dict, column: str, key: str) -> float | None:
    if column in ("paper", "enhanced"):
        return run[column].get(key)
    if key in ("first_position_s", "position_coverage"):
        return None  # solutions only
    return run["paper"]["baselines"][column].get(key)


COLUMNS = (("paper", "paper"), ("enhanced", "enhanced"),
           ("DVL-only DR", "dvl_dead_reckoning"), ("raw USBL", "usbl_raw"))


def table(results: dict[str, list[dict]]) -> str:
    """Markdown: one column group per scenario (mean over seeds)."""
    head = " | ".join(f"{sc}: {label}" for sc in results for label, _ in COLUMNS)
    lines = [f"| metric | {head} |", "|---|" + "---|" * (len(COLUMNS) * len(results))]
    for label, key in ROWS:
        cells = []
        for runs in results.values():
            for _, column in COLUMNS:
                vals = [v for v in (_pick(r, column, key) for r in runs) if v is not None]
                cells.append(_fmt(mean(vals) if vals else None, key))
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def checks(results: dict[str, list[dict]]) -> list[str]:
    """The issue's targets for enhanced mode, per scenario and seed."""
    out = []
    for sc, runs in results.items():
        for i, r in enumerate(runs):
            p, e = r["paper"], r["enhanced"]
            usbl = p["baselines"]["usbl_raw"]["mean_position_error_m"]
            ok = [e["mean_position_error_m"] <= 0.5 * p["mean_position_error_m"],
                  e["mean_position_error_m"] <= 0.5 * usbl,
                  e["max_position_error_m"] <= 0.6 * p["max_position_error_m"],
                  e["mean_yaw_error_deg"] <= 0.5]
            ratio = e["mean_position_error_m"] / p["mean_position_error_m"]
            first = _fmt(e.get("first_position_s"), "first_position_s")
            cover = _fmt(e.get("position_coverage"), "position_coverage")
            out.append(
                f"{sc} run {i + 1}: mean enh/paper {ratio:.2f}, "
                f"enh/USBL {e['mean_position_error_m'] / usbl:.2f}, max enh/paper "
                f"{e['max_position_error_m'] / p['max_position_error_m']:.2f}, yaw "
                f"{e['mean_yaw_error_deg']:.2f} deg, first position {first} s "
                f"(coverage {cover} %) -> "
                f"{'PASS' if all(ok) else 'FAIL'}")
    return out


def main() -> int:
    """Run the trials and print the table."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--scenarios", nargs="+", default=["rectangle", "lawnmower"])
    ap.add_argument("--seeds", nargs="+", type=int, default=[1, 2, 3])
    ap.add_argument("--dir", default="/tmp/navd-trials")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="scenario override passed to navd simulate (repeatable)")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    root = Path(args.dir)
    results = {sc: [run_one(sc, seed, root, args.set) for seed in args.seeds]
               for sc in args.scenarios}
    if args.json:
        print(json.dumps(results, indent=1))
        return 0
    print(table(results))
    print()
    for line in checks(results):
        print(line)
    return 0


if __name__ == "__main__":
    sys.exit(main())
