"""The ``navd`` command line. Exit codes: 0 ok, 1 failure, 2 usage/config error,
3 device error, 70 internal error, 130 interrupted. No traceback reaches a user
unless ``NAVD_DEBUG=1`` is set.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import os
import sys
from collections.abc import Sequence

from navd import __version__
from navd.commands import COMMANDS
from navd.errors import NavdError


def build_parser() -> tuple[argparse.ArgumentParser, dict[str, object]]:
    """The parser, with every available sub-command registered."""
    parser = argparse.ArgumentParser(
        prog="navd", description="IMU/DVL/USBL integrated navigation for small AUVs.",
        epilog="Exit codes: 0 ok, 1 failure, 2 usage or configuration error, 3 device error, "
               "70 internal error, 130 interrupted.")
    parser.add_argument("--version", action="version", version=f"navd {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    modules: dict[str, object] = {}
    for name, (modname, help_text) in COMMANDS.items():
        try:
            mod = importlib.import_module(modname)
        except ModuleNotFoundError as exc:
            if exc.name == modname:
                continue  # sub-command not built yet
            raise
        p = sub.add_parser(name, help=help_text, description=(mod.__doc__ or help_text).strip())
        mod.add_arguments(p)
        modules[name] = mod
    return parser, modules


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the console script."""
    try:
        parser, modules = build_parser()
        args, extra = parser.parse_known_args(argv)
        if extra:
            # argparse leaves an optional positional behind an option unparsed
            # (`navd decode dvl --serial FILE`); let the sub-command take it.
            take = getattr(modules.get(args.command), "take_extra", None)
            if take is None or not take(args, extra):
                parser.error(f"unrecognized arguments: {' '.join(extra)}")
        if not args.command:
            parser.print_help(sys.stderr)
            return 2
        return int(modules[args.command].run(args) or 0)  # type: ignore[attr-defined]
    except NavdError as exc:
        print(f"navd: {exc}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:
        # Reader went away (e.g. `navd decode ... | head`): not an error for us.
        with contextlib.suppress(OSError):
            sys.stdout = open(os.devnull, "w")  # noqa: SIM115
        return 0
    except Exception as exc:  # the last line of defence: no traceback for users
        if os.environ.get("NAVD_DEBUG") == "1":
            raise
        print(f"navd: internal error: {type(exc).__name__}: {exc} "
              "(set NAVD_DEBUG=1 for a traceback)", file=sys.stderr)
        return 70


if __name__ == "__main__":
    sys.exit(main())
