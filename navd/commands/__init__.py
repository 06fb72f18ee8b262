"""One module per ``navd`` sub-command, each with ``add_arguments`` and ``run``.

``COMMANDS`` maps a sub-command to its module; modules are imported lazily so
that ``navd decode`` does not pay for numpy or matplotlib.
"""

from __future__ import annotations

COMMANDS: dict[str, tuple[str, str]] = {
    "decode": ("navd.commands.decode", "decode a device capture to JSON lines"),
    "simulate": ("navd.commands.simulate", "simulate a lake trial: truth and raw device logs"),
    "replay": ("navd.commands.replay", "run the navigation core over a raw log"),
    "evaluate": ("navd.commands.evaluate", "compare a navigation solution with truth"),
    "run": ("navd.commands.run", "run the navigation daemon"),
    "bench": ("navd.commands.bench", "run the daemon against simulated devices"),
}
