"""Interleaved A/B of the bench's daemon CPU: a git revision (A) against the working tree (B).

The run-to-run spread of the CPU figure on a virtual machine is larger than most
changes are worth, so one run of each proves nothing (``navd.bench.compare``).
This runs ``navd bench --json`` in pairs, the order alternating (AB, BA, ...),
A from a temporary ``git worktree`` of ``--rev``, B from this checkout, both with
this checkout's virtual environment, and prints each pair and the paired
comparison. ``--env-b KEY=VALUE`` adds a variable to B only (an experiment that
needs no code change). Each arm's code is checked to be the one imported before
anything runs: the bench's daemon is ``python -m navd``, which imports from its
working directory first, so each arm runs from its own tree.

    .venv/bin/python tools/ab_cpu.py [--rev HEAD] [--pairs 8] [--duration 30]
        [--env-b KEY=VALUE ...]

Allow about 70 s a pair at the default duration; do not run anything else meanwhile.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

from navd.bench.compare import Run, compare, format_comparison

ROOT = Path(__file__).resolve().parent.parent


def _arm_env(tree: Path | None, extra: dict[str, str]) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    if tree is not None:
        env["PYTHONPATH"] = str(tree)
    env.update(extra)
    return env


def _imported_from(cwd: Path, env: dict[str, str]) -> str:
    out = subprocess.run([sys.executable, "-c", "import navd; print(navd.__file__)"],
                         cwd=cwd, env=env, capture_output=True, text=True, check=True)
    return out.stdout.strip()


def _bench(cwd: Path, env: dict[str, str], duration: float) -> Run:
    proc = subprocess.run([sys.executable, "-m", "navd", "bench", "--duration", str(duration),
                           "--json"], cwd=cwd, env=env, capture_output=True, text=True)
    try:
        return Run.from_report(json.loads(proc.stdout))
    except (ValueError, KeyError, TypeError) as exc:
        tail = (proc.stderr or proc.stdout)[-2000:]
        raise SystemExit(f"ab_cpu: a bench run failed (exit {proc.returncode}): {exc}\n{tail}"
                         ) from None


def main(argv: list[str] | None = None) -> int:
    """Run the pairs and print the comparison."""
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--rev", default="HEAD", help="the revision of arm A (default HEAD)")
    p.add_argument("--pairs", type=int, default=8)
    p.add_argument("--duration", type=float, default=30.0, help="seconds per bench run")
    p.add_argument("--env-b", action="append", default=[], metavar="KEY=VALUE",
                   help="an environment variable for arm B only (repeatable)")
    args = p.parse_args(argv)
    if args.pairs < 1:
        p.error("--pairs must be at least 1")
    extra = {}
    for item in args.env_b:
        key, sep, value = item.partition("=")
        if not sep or not key:
            p.error(f"--env-b wants KEY=VALUE, got {item!r}")
        extra[key] = value
    with tempfile.TemporaryDirectory(prefix="navd-ab-") as tmp:
        tree = Path(tmp) / "a"
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", "--quiet",
                        str(tree), args.rev], check=True)
        try:
            return _run(args, tree, extra)
        finally:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(tree)],
                           check=False)


def _run(args: argparse.Namespace, tree: Path, extra: dict[str, str]) -> int:
    arms = {"A": (tree, _arm_env(tree, {})), "B": (ROOT, _arm_env(None, extra))}
    for name, (cwd, env) in arms.items():
        where = _imported_from(cwd, env)
        if not where.startswith(str(cwd)):
            raise SystemExit(f"ab_cpu: arm {name} imports navd from {where}, not {cwd}")
        print(f"arm {name}: {where}" + (f" with {extra}" if name == "B" and extra else ""),
              flush=True)
    pairs = []
    for i in range(args.pairs):
        order = ("A", "B") if i % 2 == 0 else ("B", "A")
        got = {name: _bench(*arms[name], args.duration) for name in order}
        a, b = got["A"], got["B"]
        pairs.append((a, b))
        print(f"pair {i + 1} ({''.join(order)}): A {a.cpu:.2f} % (floor {a.floor or 0:.2f}) "
              f"B {b.cpu:.2f} % (floor {b.floor or 0:.2f}); p99 {a.latency_p99_ms or 0:.1f} / "
              f"{b.latency_p99_ms or 0:.1f} ms", flush=True)
    print(format_comparison(compare(pairs), f"A ({args.rev})", "B (working tree)"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
