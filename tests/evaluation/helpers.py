"""Hand-made NAV and truth files with known answers."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np

from navd.evaluation.navfile import TRUTH_COLUMNS, NavWriter


def straight_truth(duration: float = 100.0, dt: float = 0.1, speed: float = 1.0,
                   yaw_deg: float = 0.0) -> dict[str, np.ndarray]:
    """Truth moving north at ``speed`` m/s, columns of TRUTH_COLUMNS."""
    t = np.arange(0.0, duration + dt / 2, dt)
    z = np.zeros_like(t)
    return {"t": t, "north_m": speed * t, "east_m": z.copy(), "down_m": z + 2.0,
            "lat_deg": z + 59.0, "lon_deg": z + 10.0, "vn_m_s": z + speed, "ve_m_s": z.copy(),
            "vd_m_s": z.copy(), "u_m_s": z + speed, "v_m_s": z.copy(), "w_m_s": z.copy(),
            "roll_deg": z.copy(), "pitch_deg": z.copy(), "yaw_deg": z + yaw_deg}


def write_truth(path: Path, cols: dict[str, np.ndarray], comment: str = "test truth") -> Path:
    """Write a truth.csv like ``navd simulate`` does."""
    lines = [f"# {comment}", ",".join(TRUTH_COLUMNS)]
    n = len(cols["t"])
    lines += [",".join(f"{cols[c][i]:.9f}" for c in TRUTH_COLUMNS) for i in range(n)]
    path.write_text("\n".join(lines) + "\n")
    return path


def solutions(t: np.ndarray, north: np.ndarray, east: np.ndarray, *, vn: np.ndarray | None = None,
              ve: np.ndarray | None = None, yaw: np.ndarray | None = None,
              dr: tuple[np.ndarray, np.ndarray] | None = None,
              usbl: dict[int, tuple[float, float, float]] | None = None) -> list[SimpleNamespace]:
    """NavSolution-like objects for NavWriter."""
    n = len(t)
    z = np.zeros(n)
    vn = z if vn is None else vn
    ve = z if ve is None else ve
    yaw = z if yaw is None else yaw
    drn, dre = dr if dr is not None else (north, east)
    out = []
    for i in range(n):
        out.append(SimpleNamespace(
            t=float(t[i]), lat_deg=59.0, lon_deg=10.0, north_m=float(north[i]),
            east_m=float(east[i]), down_m=2.0, u_m_s=1.0, v_m_s=0.0, w_m_s=0.0,
            vn_m_s=float(vn[i]), ve_m_s=float(ve[i]), yaw_deg=float(yaw[i]),
            var_n_m2=1.0, var_e_m2=1.0, cov_ne_m2=0.0, var_u_m2_s2=0.01, var_v_m2_s2=0.01,
            var_w_m2_s2=0.01, flags=1,
            dr_north_m=float(drn[i]), dr_east_m=float(dre[i]),
            usbl_fix=(usbl or {}).get(i)))
    return out


def write_nav(path: Path, sols: list[SimpleNamespace], mode: str = "paper") -> Path:
    """Write a NAV file."""
    with open(path, "w", newline="") as fh:
        w = NavWriter(fh, {"mode": mode, "log": "hand-made"})
        w.write_many(sols)
    return path
