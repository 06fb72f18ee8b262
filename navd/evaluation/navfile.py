"""The NAV file (navd's navigation solution as CSV) and the simulator's truth CSV.

A NAV file opens with ``#`` comment lines (``# key: value``: format, navd version,
mode, log name, origin, loop rate), then one header line, then one row per
navigation epoch with exactly the columns of ``NAV_COLUMNS``. The ``usbl_*``
columns are empty in epochs without a USBL fix. Every column has one fixed
``printf`` format, so the same solution always gives byte-identical files.

Truth files (``navd simulate`` ``truth.csv``) have the same shape: ``#`` lines,
a header line, numeric rows.
"""

from __future__ import annotations

import io
import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any, Final, TextIO

import numpy as np

from navd.errors import UsageError

NAV_FORMAT_ID: Final = "navd-nav v1"

#: (column, printf format) in file order.
_NAV_FORMATS: Final = (
    ("t", "%.6f"),
    ("lat_deg", "%.9f"), ("lon_deg", "%.9f"),
    ("north_m", "%.4f"), ("east_m", "%.4f"), ("down_m", "%.4f"),
    ("u_m_s", "%.5f"), ("v_m_s", "%.5f"), ("w_m_s", "%.5f"),
    ("vn_m_s", "%.5f"), ("ve_m_s", "%.5f"),
    ("yaw_deg", "%.4f"),
    ("var_n", "%.6e"), ("var_e", "%.6e"), ("cov_ne", "%.6e"),
    ("var_u", "%.6e"), ("var_v", "%.6e"), ("var_w", "%.6e"),
    ("flags", "%d"),
    ("dr_north_m", "%.4f"), ("dr_east_m", "%.4f"),
    ("usbl_t", "%.6f"), ("usbl_north_m", "%.4f"), ("usbl_east_m", "%.4f"),
)
NAV_COLUMNS: Final = tuple(name for name, _ in _NAV_FORMATS)
_N_BASE: Final = NAV_COLUMNS.index("usbl_t")
_BASE_FMT: Final = ",".join(f for _, f in _NAV_FORMATS[:_N_BASE])
_FIX_FMT: Final = "," + ",".join(f for _, f in _NAV_FORMATS[_N_BASE:]) + "\n"
_NO_FIX: Final = "," * (len(NAV_COLUMNS) - _N_BASE) + "\n"
#: NAV column -> ``NavSolution`` attribute, where the names differ
_ATTR: Final = {"var_n": "var_n_m2", "var_e": "var_e_m2", "cov_ne": "cov_ne_m2",
                "var_u": "var_u_m2_s2", "var_v": "var_v_m2_s2", "var_w": "var_w_m2_s2"}

TRUTH_COLUMNS: Final = ("t", "north_m", "east_m", "down_m", "lat_deg", "lon_deg",
                        "vn_m_s", "ve_m_s", "vd_m_s", "u_m_s", "v_m_s", "w_m_s",
                        "roll_deg", "pitch_deg", "yaw_deg")
#: the truth columns evaluation cannot do without
TRUTH_REQUIRED: Final = ("t", "north_m", "east_m", "vn_m_s", "ve_m_s", "yaw_deg")

_EMPTY_FIELD = re.compile(r"(?<=,)(?=,|$)|^(?=,)", re.MULTILINE)


class NavFileError(UsageError):
    """A NAV or truth file that cannot be read or lacks required columns."""


def _fix_fields(fix: Any) -> tuple[float, float, float]:
    """``(t_validity, north_m, east_m)`` from a fix object or a plain tuple."""
    if hasattr(fix, "t_validity"):
        return float(fix.t_validity), float(fix.north_m), float(fix.east_m)
    t, n, e = fix[:3]
    return float(t), float(n), float(e)


def _num(x: Any) -> float:
    return float("nan") if x is None else float(x)


def format_row(sol: Any) -> str:
    """One NAV line (with ``\\n``) for a ``navd.fusion.solution.NavSolution``."""
    try:
        base = _BASE_FMT % (
            sol.t, sol.lat_deg, sol.lon_deg, sol.north_m, sol.east_m, sol.down_m,
            sol.u_m_s, sol.v_m_s, sol.w_m_s, sol.vn_m_s, sol.ve_m_s, sol.yaw_deg,
            sol.var_n_m2, sol.var_e_m2, sol.cov_ne_m2, sol.var_u_m2_s2, sol.var_v_m2_s2,
            sol.var_w_m2_s2, int(sol.flags), sol.dr_north_m, sol.dr_east_m)
    except TypeError:  # a None somewhere (e.g. no dead-reckoning yet): slow path
        vals = [_num(getattr(sol, _ATTR.get(c, c))) for c in NAV_COLUMNS[:_N_BASE]]
        vals[NAV_COLUMNS.index("flags")] = int(sol.flags or 0)
        base = _BASE_FMT % tuple(vals)
    fix = sol.usbl_fix
    return base + (_NO_FIX if fix is None else _FIX_FMT % _fix_fields(fix))


class NavWriter:
    """Write a NAV file to an open text stream, one epoch at a time.

    Args:
        fh: text stream (opened with ``newline=""`` or in binary-safe mode).
        meta: ``# key: value`` lines written before the header, in order.
    """

    def __init__(self, fh: TextIO, meta: Mapping[str, Any] | None = None) -> None:
        self._fh = fh
        self.rows = 0
        lines = [f"# format: {NAV_FORMAT_ID}\n"]
        lines += [f"# {k}: {v}\n" for k, v in (meta or {}).items()]
        lines.append(",".join(NAV_COLUMNS) + "\n")
        fh.write("".join(lines))

    def write(self, sol: Any) -> None:
        """Append one ``NavSolution``."""
        self._fh.write(format_row(sol))
        self.rows += 1

    def write_many(self, sols: Iterable[Any]) -> None:
        """Append several solutions in one write."""
        rows = [format_row(s) for s in sols]
        self._fh.write("".join(rows))
        self.rows += len(rows)


@dataclass(frozen=True, slots=True)
class Table:
    """A numeric CSV table: column name -> float array, plus its ``#`` metadata."""

    columns: dict[str, np.ndarray]
    meta: dict[str, str] = field(default_factory=dict)
    path: str = ""

    def __getitem__(self, name: str) -> np.ndarray:
        return self.columns[name]

    def __contains__(self, name: object) -> bool:
        return name in self.columns

    def __len__(self) -> int:
        return len(self.columns["t"]) if "t" in self.columns else 0


def parse_table(text: str, path: str = "<string>") -> Table:
    """Parse ``#`` comment lines, a header line and numeric rows (empty = NaN)."""
    meta: dict[str, str] = {}
    pos = 0
    header: list[str] | None = None
    while pos < len(text):
        end = text.find("\n", pos)
        end = len(text) if end < 0 else end
        line = text[pos:end].strip()
        pos = end + 1
        if not line:
            continue
        if line.startswith("#"):
            key, sep, value = line[1:].partition(":")
            if not sep:  # "# origin lat_deg=... lon_deg=..." (navd simulate's truth.csv)
                key, _, value = line[1:].strip().partition(" ")
            if key.strip():
                meta[key.strip()] = value.strip()
            continue
        header = [h.strip() for h in line.split(",")]
        break
    if header is None:
        raise NavFileError(f"{path}: no header line")
    body = _EMPTY_FIELD.sub("nan", text[pos:].replace("\r", "")) if pos < len(text) else ""
    try:
        data = np.loadtxt(io.StringIO(body), delimiter=",", ndmin=2, comments="#",
                          dtype=np.float64) if body.strip() else np.empty((0, len(header)))
    except ValueError as exc:
        raise NavFileError(f"{path}: bad data: {exc}") from exc
    if data.shape[1] != len(header):
        raise NavFileError(f"{path}: {data.shape[1]} fields per row, header has {len(header)}")
    cols = {name: data[:, i].copy() for i, name in enumerate(header)}
    return Table(columns=cols, meta=meta, path=path)


def read_table(path: str, required: Iterable[str] = ()) -> Table:
    """Read a ``#``-commented numeric CSV file, checking ``required`` columns.

    Raises:
        NavFileError: unreadable file, bad rows, or a required column missing.
    """
    try:
        with open(path, encoding="utf-8") as fh:
            text = fh.read()
    except OSError as exc:
        raise NavFileError(f"cannot read {path}: {exc.strerror or exc}") from exc
    except UnicodeDecodeError as exc:
        raise NavFileError(f"{path}: not a text file") from exc
    table = parse_table(text, path)
    missing = [c for c in required if c not in table.columns]
    if missing:
        raise NavFileError(f"{path}: missing column(s) {', '.join(missing)}")
    if len(table) and np.any(np.diff(table["t"]) < 0):
        raise NavFileError(f"{path}: times go backwards")
    return table


def read_nav(path: str) -> Table:
    """Read a NAV file (every column of ``NAV_COLUMNS`` required)."""
    return read_table(path, NAV_COLUMNS)


def read_truth(path: str) -> Table:
    """Read a truth CSV (``TRUTH_REQUIRED`` columns required)."""
    return read_table(path, TRUTH_REQUIRED)


def parse_origin(text: str | None) -> tuple[float, float, float] | None:
    """``"lat,lon[,h]"`` (a NAV ``# origin:`` line) or ``"lat_deg=.. lon_deg=.. alt_m=.."``
    (a truth ``# origin`` line) -> ``(lat, lon, h)``, or None."""
    if not text:
        return None
    if "=" in text:
        kv = dict(re.findall(r"(\w+)=([-+0-9.eE]+)", text))
        try:
            return (float(kv["lat_deg"]), float(kv["lon_deg"]),
                    float(kv.get("alt_m", kv.get("height_m", 0.0))))
        except (KeyError, ValueError):
            return None
    try:
        parts = [float(p) for p in text.replace(" ", "").split(",") if p]
    except ValueError:
        return None
    if len(parts) == 2:
        parts.append(0.0)
    return (parts[0], parts[1], parts[2]) if len(parts) == 3 else None


def format_origin(origin: tuple[float, float, float]) -> str:
    """The ``# origin:`` value for ``(lat, lon, h)``."""
    return f"{origin[0]:.9f},{origin[1]:.9f},{origin[2]:.3f}"
