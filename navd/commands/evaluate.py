"""Compare a navigation solution (NAV file from ``navd replay``) with truth.

Truth (``truth.csv`` from ``navd simulate``) is interpolated to the solution's
epochs. Reports the paper's section 4 metrics: mean and max horizontal position
error, mean horizontal velocity error, mean |yaw error|, the end-point deviation
and its ratio to the distance travelled, for the solution and for two baselines:
DVL-only dead reckoning and the raw USBL fixes.
"""

from __future__ import annotations

import argparse
import json
import os
import sys

from navd.errors import UsageError


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Register the evaluate arguments."""
    p.add_argument("nav", metavar="NAV", help="navigation solution CSV (navd replay --out)")
    p.add_argument("truth", metavar="TRUTH", help="truth CSV (navd simulate: DIR/truth.csv)")
    p.add_argument("--json", action="store_true",
                   help="print one JSON object instead of a table")
    p.add_argument("--plot", metavar="DIR",
                   help="also write PNG figures (trajectory, position/velocity/yaw error) to DIR")


def run(args: argparse.Namespace) -> int:
    """Evaluate, print the table or JSON, optionally write the figures."""
    from navd.evaluation.navfile import read_nav, read_truth
    from navd.evaluation.report import evaluate

    for path in (args.nav, args.truth):
        if not os.path.isfile(path):
            raise UsageError(f"no such file: {path}")
    nav = read_nav(args.nav)
    truth = read_truth(args.truth)
    ev = evaluate(nav, truth)
    written: list[str] = []
    if args.plot:
        from navd.evaluation.plots import write_plots

        try:
            written = write_plots(ev, nav, args.plot)
        except ImportError as exc:
            raise UsageError(f"--plot needs matplotlib (pip install 'navd[plot]'): {exc}") from exc
        except OSError as exc:
            raise UsageError(f"cannot write plots to {args.plot}: {exc.strerror or exc}") from exc
    if args.json:
        doc = ev.as_dict()
        if written:
            doc["plots"] = written
        sys.stdout.write(json.dumps(doc, allow_nan=False, sort_keys=False) + "\n")
    else:
        sys.stdout.write(ev.table())
        for path in written:
            sys.stdout.write(f"wrote {path}\n")
    return 0
