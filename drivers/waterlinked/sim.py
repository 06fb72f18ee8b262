"""Sans-IO simulated DVL A125 on the TCP JSON API (device side of notes §3-§5).

Feed it host bytes with :meth:`SimDvl.receive_data`; it returns the JSON
responses a real unit gives. :meth:`velocity` and :meth:`position` encode reports
from supplied values. No I/O and no clock: Unix time is passed in.

Behaviour not in the docs is marked [inferred]: the text of error messages, the
A125 product id 21037 (notes §5), and ignoring undecodable input silently.
"""

from __future__ import annotations

import re
from collections import deque
from collections.abc import Callable
from dataclasses import replace
from datetime import UTC, datetime
from typing import Any, Final

from drivers._core import FrameError
from drivers.waterlinked.json_codec import Decoder, encode
from drivers.waterlinked.messages import (
    Command,
    Covariance,
    PositionLocal,
    Response,
    Transducer,
    VelocityReport,
)

#: get_config defaults (DOCS-JSON; speed of sound 1481 as in WLDVL's defaults).
DEFAULT_CONFIG: Final = {"speed_of_sound": 1481.0, "acoustic_enabled": True,
                         "dark_mode_enabled": False, "mounting_rotation_offset": 0.0,
                         "range_mode": "auto", "periodic_cycling_enabled": True}
#: range_mode grammar: auto, =a, a<=b (a, b in 0-4), wt (DOCS-JSON, DOCS-RANGE).
RANGE_MODE: Final = re.compile(r"auto|wt|=[0-4]|[0-4]<=[0-4]")
MAX_PINGS: Final = 15  # trigger_ping queues up to 15 pings (DOCS-JSON)
#: Formats that predate covariance/time_of_validity/time_of_transmission (§1).
PRE_V3: Final = frozenset({"json_v1", "json_v2"})


def _check_config(params: dict[str, Any]) -> str:
    """Empty if ``params`` is a valid set_config subset, else the reason."""
    for key, value in params.items():
        if key not in DEFAULT_CONFIG:
            return f"Unknown parameter: {key}"  # [inferred] wording
        if key in ("speed_of_sound", "mounting_rotation_offset"):
            lo, hi = (1000, 2000) if key == "speed_of_sound" else (0, 360)  # DOCS-CFG
            if isinstance(value, bool) or not isinstance(value, int | float) \
                    or not lo <= value <= hi:
                return f"{key} must be a number in {lo}-{hi}"
        elif key == "range_mode":
            if not isinstance(value, str) or not RANGE_MODE.fullmatch(value):
                return f"Invalid range_mode: {value!r}"
        elif not isinstance(value, bool):
            return f"{key} must be a boolean"
    return ""


class SimDvl:
    """A simulated DVL A125: commands in, responses and reports out."""

    def __init__(self, fmt: str = "json_v3.1", product_name: str = "DVL A125",
                 product_id: int = 21037, version: str = "2.7.2") -> None:
        self.format = fmt
        self.config: dict[str, Any] = dict(DEFAULT_CONFIG)
        self.version_info = {"chipid": "0xf1440c09140b99", "hardware_revision": 4,
                             "product_id": product_id, "product_name": product_name,
                             "variant": "standard", "version_short": version,
                             "version": version, "is_ready": True}
        self.ntp_address = "auto"
        self.ntp_synced = False
        self.pending_pings = 0
        self.dr_resets = 0
        self.gyro_calibrations = 0
        self.bad_input = 0  # undecodable host bytes (ignored [inferred])
        self.commands: deque[str] = deque(maxlen=256)  # names of recent commands
        self._decoder = Decoder()
        self._handlers: dict[str, Callable[[dict[str, Any], float], tuple[str, Any]]] = {
            "get_config": lambda p, now: ("", dict(self.config)),
            "set_config": self._set_config,
            "reset_dead_reckoning": self._reset_dr,
            "calibrate_gyro": self._calibrate,
            "trigger_ping": self._trigger_ping,
            "get_version_info": lambda p, now: ("", dict(self.version_info)),
            "set_time_ntp": self._set_ntp,
            "get_time_ntp": lambda p, now: ("", {"ntp_address": self.ntp_address}),
            "set_time_manual": self._set_time_manual,
            "get_time_status": lambda p, now: ("", self._time_status(now)),
            "force_sync_ntp": self._force_sync,
        }

    # ------------------------------------------------------------- commands

    def receive_data(self, data: bytes, now: float = 0.0) -> bytes:
        """Feed host bytes (``now``: Unix time, s); return the response lines."""
        self._decoder.receive_data(data)
        out = []
        while (ev := self._decoder.next_event()) is not None:
            if isinstance(ev, Command):
                out.append(encode(self.respond(ev, now)))
            elif isinstance(ev, FrameError):
                self.bad_input += 1
        return b"".join(out)

    def respond(self, cmd: Command, now: float = 0.0) -> Response:
        """The response to one command."""
        self.commands.append(cmd.command)
        handler = self._handlers.get(cmd.command)
        if handler is None:
            return self._response(cmd.command, f"Unknown command: {cmd.command}", None)
        error, result = handler(dict(cmd.parameters or {}), now)
        return self._response(cmd.command, error, None if error else result)

    def _response(self, name: str, error: str, result: Any) -> Response:
        return Response(name, not error, error, result, self.format)

    def _set_config(self, params: dict[str, Any], now: float) -> tuple[str, Any]:
        error = _check_config(params)
        if not error:
            for key, value in params.items():
                is_num = key in ("speed_of_sound", "mounting_rotation_offset")
                self.config[key] = float(value) if is_num else value  # floats since 2.2.1
        return error, None

    def _reset_dr(self, params: dict[str, Any], now: float) -> tuple[str, Any]:
        self.dr_resets += 1
        return "", None

    def _calibrate(self, params: dict[str, Any], now: float) -> tuple[str, Any]:
        self.gyro_calibrations += 1
        return "", None

    def _trigger_ping(self, params: dict[str, Any], now: float) -> tuple[str, Any]:
        if self.config["acoustic_enabled"]:  # DOCS-JSON: only with acoustic_enabled=false
            return "Trigger ping requires acoustic_enabled=false", None
        if self.pending_pings >= MAX_PINGS:
            return "Ping queue is full", None
        self.pending_pings += 1
        return "", None

    def _set_ntp(self, params: dict[str, Any], now: float) -> tuple[str, Any]:
        addr = params.get("ntp_address")
        if not isinstance(addr, str) or not addr:
            return "ntp_address must be an address or \"auto\"", None
        self.ntp_address = addr
        return "", None

    def _set_time_manual(self, params: dict[str, Any], now: float) -> tuple[str, Any]:
        if self.ntp_synced:  # DOCS-JSON example response, verbatim
            return "Manual time not allowed when NTP is synchronized", None
        if not isinstance(params.get("now"), str):
            return "now must be an RFC3339 time", None
        return "", None

    def _time_status(self, now: float) -> dict[str, Any]:
        stamp = datetime.fromtimestamp(now, UTC).strftime("%Y-%m-%dT%H:%M:%SZ")
        return {"system_time": stamp, "ntp_synced": self.ntp_synced,
                "ntp_synced_to": self.ntp_address if self.ntp_synced else "",
                "ntp_seconds_since_last_sync": None}

    def _force_sync(self, params: dict[str, Any], now: float) -> tuple[str, Any]:
        # DOCS-JSON: outer success true while the inner result can say it failed
        return "", {"success": self.ntp_synced,
                    "message": "NTP force-sync successful" if self.ntp_synced
                    else "NTP force-sync not successful within timeout",
                    "status": self._time_status(now)}

    # ------------------------------------------------------------- reports

    def velocity(self, vx: float, vy: float, vz: float, *, tov_us: int,
                 altitude: float | None = None, valid: bool = True, time_ms: float = 200.0,
                 fom: float = 0.001, covariance: Covariance | None = None,
                 transducers: tuple[Transducer, ...] = (), status: int = 0,
                 tot_us: int | None = None) -> bytes:
        """One velocity report line; ``velocity_water`` while range_mode is "wt" (DOCS-WT)."""
        water = self.config["range_mode"] == "wt"
        cov = covariance or ((fom**2, 0.0, 0.0), (0.0, fom**2, 0.0), (0.0, 0.0, fom**2))
        report = VelocityReport(
            vx=vx, vy=vy, vz=vz, velocity_valid=valid, time=time_ms, fom=fom, covariance=cov,
            altitude=None if water else (altitude if altitude is not None else -1.0),
            transducers=transducers, status=status, time_of_validity=tov_us,
            time_of_transmission=tot_us if tot_us is not None else tov_us + 150_000,
            format=self.format, water=water)
        if self.format in PRE_V3:
            report = replace(report, covariance=None, time_of_validity=None,
                             time_of_transmission=None, water=False)
        return encode(report)

    def position(self, x: float, y: float, z: float, *, ts: float, std: float = 0.01,
                 roll: float = 0.0, pitch: float = 0.0, yaw: float = 0.0,
                 status: int = 0) -> bytes:
        """One dead-reckoning report line (m, s, degrees)."""
        return encode(PositionLocal(x=x, y=y, z=z, ts=ts, std=std, roll=roll, pitch=pitch,
                                    yaw=yaw, status=status, format=self.format))
