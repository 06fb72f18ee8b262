"""Run the navigation daemon with a YAML configuration.

The configuration is checked completely before anything starts: an unknown key,
a wrong type or a missing device prints the key and the reason and exits 2.
SIGTERM/SIGINT stop cleanly (exit 0); SIGHUP reopens the recorder file.
"""

from __future__ import annotations

import argparse
import asyncio


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Register the run arguments."""
    p.add_argument("--config", "-c", required=True, metavar="FILE", help="YAML configuration")
    p.add_argument("--check", action="store_true",
                   help="check the configuration and exit (0 if it is valid)")


def run(args: argparse.Namespace) -> int:
    """Load the config, configure logging, run the daemon until stopped."""
    from navd.config import load_config

    cfg = load_config(args.config)
    if args.check:
        print(f"{args.config}: configuration OK")
        return 0
    from navd.logging import configure_logging

    configure_logging(cfg.logging.level, cfg.logging.format)
    from navd.daemon import Daemon

    async def main() -> int:
        return await Daemon(cfg).run()

    return asyncio.run(main())
