"""Run the navigation core over a raw log and write the solution as a NAV file.

The log's records go, in order, through the same decoders and converters the
daemon uses (``navd.sources``) into the ``Navigator``, which is stepped at the
daemon's fixed loop rate on the log's time base (``navd.replay``); a log the
daemon recorded carries its loop's start and rate (a ``loop`` NOTE), and the
replay steps on that same grid unless ``--rate`` is given. The same log and
options always give a byte-identical NAV file.

Each setting is taken from the first of: the command line, ``--config``, what
the log recorded (header ``fusion_mode``/``loop_rate_hz``/``origin``, the USBL
stream's ``mode``/``station_ned``/``origin``), ``scenario.yaml`` beside the
log (``navd simulate`` writes one), the defaults (enhanced, 50 Hz, relay).
The origin is the exception: ``--origin``, then the log, then
``scenario.yaml``, then ``--config`` (a config's origin is that of the vehicle
now, the log's that of the run). Without ``--config``, the lever arms and USBL
station of a ``scenario.yaml`` are used (the station as the fusion core's
``usbl_station_ned_m``).
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import os
import sys
from pathlib import Path
from typing import Any, TextIO

from navd.errors import NavdError, UsageError

Vec3 = tuple[float, float, float]


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Register the replay arguments."""
    p.add_argument("log", metavar="LOG", help="raw log (.navdlog) from navd simulate or record")
    p.add_argument("--mode", choices=("paper", "enhanced"), default=None,
                   help="fusion mode (default: config, then the log's, else enhanced)")
    p.add_argument("--out", metavar="NAV", default=None,
                   help="NAV file to write; default: LOG with the suffix .nav.csv "
                        "(raw.navdlog -> raw.nav.csv); '-' for stdout")
    p.add_argument("--config", metavar="FILE", help="daemon YAML config (fusion, loop, usbl)")
    p.add_argument("--rate", metavar="HZ", type=float, default=None,
                   help="fusion loop rate; given, it overrides the loop the log recorded "
                        "(default: config, then the log's, else 50)")
    p.add_argument("--output-rate", metavar="HZ", type=float, default=10.0,
                   help="rows per second in the NAV file (default 10, the NMEA rate; 0 = "
                        "every loop tick). The filter steps at the loop rate regardless")
    p.add_argument("--jobs", type=int, choices=(1, 2), default=None,
                   help="2: decode the IMU and DVL streams in a second process (same output); "
                        "default: 2 for logs over 16 MiB on a multi-core machine")
    p.add_argument("--origin", metavar="LAT,LON[,H]", help="origin of the local NED frame")
    p.add_argument("--usbl-mode", choices=("relay", "reverse"), default=None,
                   help="how USBL fixes reach the vehicle (default: from config/scenario)")
    p.add_argument("--quiet", action="store_true", help="no summary line on stderr")


def default_out(log: str) -> str:
    """``LOG`` with its suffix replaced by ``.nav.csv``."""
    return str(Path(log).with_suffix(".nav.csv"))


def _parse_origin(text: str) -> Vec3:
    try:
        parts = [float(p) for p in text.split(",")]
    except ValueError:
        parts = []
    if len(parts) not in (2, 3) or not -90 < parts[0] < 90 or not -180 <= parts[1] <= 180:
        raise UsageError(f"--origin: expected LAT,LON[,H] in degrees, got {text!r}")
    return (parts[0], parts[1], parts[2] if len(parts) == 3 else 0.0)


def _origin_of(doc: Any) -> Vec3 | None:
    """An origin from a header/scenario value: mapping or [lat, lon(, h)]."""
    if isinstance(doc, dict):
        lat, lon = doc.get("lat_deg", doc.get("lat")), doc.get("lon_deg", doc.get("lon"))
        h = doc.get("alt_m", doc.get("height_m", doc.get("h", 0.0)))
        if isinstance(lat, int | float) and isinstance(lon, int | float):
            return (float(lat), float(lon), float(h or 0.0))
    if isinstance(doc, list | tuple) and len(doc) in (2, 3):
        try:
            return (float(doc[0]), float(doc[1]), float(doc[2]) if len(doc) == 3 else 0.0)
        except (TypeError, ValueError):
            return None
    return None


def peek_log(log: str, limit: int = 1 << 18) -> tuple[dict[str, Any], dict[int, Any]]:
    """The header and the stream declarations at the start of a raw log."""
    from navd.rawlog import RawLogReader

    reader = RawLogReader()
    try:
        with open(log, "rb") as fh:
            for _ in reader.feed(fh.read(limit)):
                pass
    except OSError as exc:
        raise UsageError(f"cannot read {log}: {exc.strerror or exc}") from exc
    return reader.header, reader.streams


def _read_scenario(log: str) -> dict[str, Any]:
    path = Path(log).with_name("scenario.yaml")
    if not path.is_file():
        return {}
    import yaml

    try:
        doc = yaml.safe_load(path.read_text(encoding="utf-8"))
    except (OSError, yaml.YAMLError) as exc:
        raise UsageError(f"cannot read {path}: {exc}") from exc
    return doc if isinstance(doc, dict) else {}


@dataclasses.dataclass(slots=True)
class Setup:
    """Everything a replay needs besides the log's bytes."""

    mode: str
    rate_hz: float
    fusion: Any
    usbl_mode: str
    station_ned: Vec3 | None
    station_geodetic: Vec3 | None
    beacon_id: int | None
    origin_cli: Vec3 | None
    origin_scenario: Vec3 | None
    origin_config: Vec3 | None


def _fusion_config(cfg: Any, scen: dict[str, Any]) -> Any:
    """``FusionConfig`` from the config file, else defaults with the scenario's lever arms
    and USBL station."""
    from navd.fusion.config import FusionConfig

    if cfg is not None:
        return cfg.fusion if cfg.fusion is not None else FusionConfig()
    fusion = FusionConfig()
    arms = scen.get("lever_arms")
    if isinstance(arms, dict):  # a simulated vehicle: use its geometry
        fusion = dataclasses.replace(
            fusion, lever_arm_dvl_m=tuple(arms.get("dvl_m", fusion.lever_arm_dvl_m)),
            lever_arm_usbl_m=tuple(arms.get("usbl_m", fusion.lever_arm_usbl_m)))
    station = _scenario_station(scen)
    if station is not None:  # ... and its USBL station (relay: the centre of the fixes' ellipses)
        fusion = dataclasses.replace(fusion, usbl_station_ned_m=station)
    return fusion


def _scenario_station(scen: dict[str, Any]) -> Vec3 | None:
    """The USBL station of a ``scenario.yaml`` in local NED (m), or None."""
    st = scen.get("station")
    if not isinstance(st, dict):
        return None
    return (float(st.get("north_m", 0.0)), float(st.get("east_m", 0.0)),
            float(st.get("down_m", 0.0)))


def _usbl(args: argparse.Namespace, cfg: Any, scen: dict[str, Any], header: dict[str, Any],
          streams: dict[int, Any]) -> tuple[str, Vec3 | None, Vec3 | None]:
    """USBL mode, station in local NED, station as (lat, lon, depth)."""
    usbl_cfg = cfg.devices.usbl if cfg is not None else None
    scen_usbl = scen.get("usbl") if isinstance(scen.get("usbl"), dict) else {}
    extra = next((i.extra for i in streams.values() if i.protocol == "seatrac"), {})
    mode = (args.usbl_mode or (usbl_cfg.mode if usbl_cfg is not None else None)
            or extra.get("mode") or scen_usbl.get("mode") or header.get("usbl_mode") or "relay")
    if mode not in ("relay", "reverse"):
        raise UsageError(f"unknown USBL mode {mode!r} (relay or reverse)")
    if usbl_cfg is not None and usbl_cfg.beacon is not None:
        b = usbl_cfg.beacon
        return mode, None, (b.lat_deg, b.lon_deg, b.depth_m)
    recorded = extra.get("station_ned")
    if isinstance(recorded, list) and len(recorded) == 3:
        return mode, (float(recorded[0]), float(recorded[1]), float(recorded[2])), None
    return mode, _scenario_station(scen), None


def _beacon_id(cfg: Any, scen: dict[str, Any], streams: dict[int, Any]) -> int | None:
    """Whose USBL fixes are ours: config, then the recorded stream, then the scenario."""
    if cfg is not None and cfg.devices.usbl is not None:
        return int(cfg.devices.usbl.beacon_id)
    extra = next((i.extra for i in streams.values() if i.protocol == "seatrac"), {})
    if isinstance(extra.get("beacon_id"), int):
        return int(extra["beacon_id"])
    st = scen.get("station")
    if isinstance(st, dict) and isinstance(st.get("beacon_id"), int):
        return int(st["beacon_id"])
    return None


def make_setup(args: argparse.Namespace) -> Setup:
    """Resolve config file, scenario beside the log and options into a ``Setup``."""
    scen = _read_scenario(args.log)
    cfg = None
    if args.config:
        from navd.config import load_config
        from navd.fusion.config import FusionConfig

        cfg = load_config(args.config, FusionConfig)
    header, streams = peek_log(args.log)
    usbl_mode, station_ned, station_geo = _usbl(args, cfg, scen, header, streams)
    mode = args.mode or (cfg.fusion_mode if cfg is not None else None) or header.get(
        "fusion_mode") or "enhanced"
    if mode not in ("paper", "enhanced"):
        raise UsageError(f"unknown fusion mode {mode!r} (paper or enhanced)")
    rate = args.rate or (cfg.loop.rate_hz if cfg is not None else None) or header.get(
        "loop_rate_hz") or 50.0
    if not 1.0 <= rate <= 1000.0:
        raise UsageError(f"--rate: expected 1..1000 Hz, got {rate}")
    o_cfg = None
    if cfg is not None:
        o_cfg = (cfg.origin.lat_deg, cfg.origin.lon_deg, cfg.origin.height_m)
    return Setup(mode, rate, _fusion_config(cfg, scen), usbl_mode, station_ned, station_geo,
                 _beacon_id(cfg, scen, streams),
                 _parse_origin(args.origin) if args.origin else None,
                 _origin_of(scen.get("origin")), o_cfg)


def resolve_origin(setup: Setup, header: dict[str, Any], streams: dict[int, Any]) -> Vec3:
    """The origin by the precedence in the module docstring.

    Raises:
        UsageError: none of the sources gives one.
    """
    found = setup.origin_cli or _origin_of(header.get("origin"))
    if found is None:
        for info in streams.values():
            found = found or _origin_of(info.extra.get("origin"))
    found = found or setup.origin_scenario or setup.origin_config
    if found is None:
        raise UsageError("the log names no origin and there is no scenario.yaml beside it: "
                         "pass --origin LAT,LON[,H] or --config FILE")
    return found


class _Output:
    """The NAV file, its header written once the origin is known, rows buffered."""

    def __init__(self, fh: TextIO, setup: Setup, log: str) -> None:
        from navd.evaluation.navfile import format_row

        self._format = format_row
        self.fh, self.setup, self.log = fh, setup, log
        self.rows: list[str] = []
        self.started = False

    def start(self, origin: Vec3) -> None:
        from navd import __version__
        from navd.evaluation.navfile import NavWriter, format_origin

        NavWriter(self.fh, {
            "navd_version": __version__, "mode": self.setup.mode,
            "log": os.path.basename(self.log), "origin": format_origin(origin),
            "rate_hz": f"{self.setup.rate_hz:g}", "usbl_mode": self.setup.usbl_mode})
        self.started = True

    def emit(self, sol: Any) -> None:
        self.rows.append(self._format(sol))
        if len(self.rows) >= 8192:
            self.flush()

    def flush(self) -> None:
        self.fh.write("".join(self.rows))
        self.rows.clear()


def _navigator_factory(setup: Setup, sources: Any, out: _Output) -> Any:
    def make_navigator(reader: Any) -> Any:
        from navd.fusion.estimator import Navigator

        origin = resolve_origin(setup, reader.header, reader.streams)
        sources.origin = origin
        if setup.station_geodetic is not None:
            from navd.geodesy import LocalFrame

            lat, lon, depth = setup.station_geodetic
            n, e, _ = LocalFrame(*origin).from_geodetic(lat, lon, origin[2])
            sources.station_ned = (n, e, depth)
        if setup.usbl_mode == "reverse" and sources.station_ned is None:
            raise UsageError("USBL mode 'reverse' needs the surveyed beacon position "
                             "(devices.usbl.beacon in --config, or station in scenario.yaml)")
        for name in sources.streams:  # streams declared before the origin was known
            src = sources.source(name)
            if hasattr(src, "station_ned"):
                src.station_ned, src.origin = sources.station_ned, origin
        out.start(origin)
        return Navigator(setup.fusion, mode=setup.mode, origin=origin)
    return make_navigator


def _summary(stats: Any, setup: Setup, out_path: str) -> str:
    errs = ", ".join(f"{n} {s.decode_errors}" for n, s in stats.streams.items())
    if stats.read is not None and stats.read.corrupt_records:
        errs += f"; {stats.read.corrupt_records} corrupt log records"
    speed = stats.log_duration_s / stats.wall_s if stats.wall_s > 0 else 0.0
    return (f"navd replay: {stats.epochs} epochs ({setup.mode}, {setup.rate_hz:g} Hz), "
            f"{stats.measurements} measurements from {stats.data_records} records, "
            f"decode errors: {errs or 'none'}; {stats.log_duration_s:.1f} s of log in "
            f"{stats.wall_s:.2f} s ({speed:.0f}x real time) -> {out_path}")


def run(args: argparse.Namespace) -> int:
    """Replay the log, write the NAV file, print a summary to stderr."""
    from navd.replay import replay_file
    from navd.sources import Sources

    if not os.path.isfile(args.log):
        raise UsageError(f"no such file: {args.log}")
    setup = make_setup(args)
    out_path = args.out or default_out(args.log)
    if args.output_rate < 0:
        raise UsageError(f"--output-rate: expected >= 0 Hz, got {args.output_rate}")
    every = 1 if args.output_rate == 0 else max(1, round(setup.rate_hz / args.output_rate))
    sources = Sources(setup.usbl_mode, setup.station_ned, beacon_id=setup.beacon_id)
    with contextlib.ExitStack() as stack:
        try:
            fh = sys.stdout if out_path == "-" else stack.enter_context(
                open(out_path, "w", encoding="utf-8", newline=""))
        except OSError as exc:
            raise UsageError(f"cannot write {out_path}: {exc.strerror or exc}") from exc
        out = _Output(fh, setup, args.log)
        try:
            stats = replay_file(args.log, sources, _navigator_factory(setup, sources, out),
                                out.emit, setup.rate_hz, follow_grid=args.rate is None,
                                output_every=every, jobs=args.jobs)
        except OSError as exc:
            raise NavdError(f"replay of {args.log} failed: {exc.strerror or exc}") from exc
        out.flush()
    if not out.started:
        raise UsageError(f"{args.log}: no device data in the log")
    if not args.quiet:
        print(_summary(stats, setup, out_path), file=sys.stderr)
    return 0
