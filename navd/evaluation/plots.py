"""Figures like the paper's 7-14: trajectory, position, velocity and yaw errors.

matplotlib is imported lazily with the non-interactive Agg backend, so neither
``navd evaluate`` without ``--plot`` nor a headless machine needs a display.
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from navd.evaluation.baselines import usbl_errors, usbl_fixes
from navd.evaluation.metrics import position_errors, velocity_errors, yaw_errors
from navd.evaluation.navfile import Table
from navd.evaluation.report import Evaluation

#: figure name -> file name
FIGURES = {
    "trajectory": "trajectory.png",
    "position_error": "position_error.png",
    "velocity_error": "velocity_error.png",
    "yaw_error": "yaw_error.png",
}


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(plt: Any, fig: Any, path: str) -> str:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _title(ev: Evaluation, what: str) -> str:
    mode = f" ({ev.mode})" if ev.mode else ""
    return f"{what}{mode}"


def plot_trajectory(plt: Any, ev: Evaluation, nav: Table, path: str) -> str:
    """Trajectory against truth, with DVL-only dead reckoning and the USBL fixes (fig. 7-8)."""
    fig, ax = plt.subplots(figsize=(7, 6))
    tr = ev.track
    ax.plot(tr.east_m, tr.north_m, "k-", lw=1.2, label="truth")
    ax.plot(nav["east_m"], nav["north_m"], "C0-", lw=1.0, label="navd")
    if np.isfinite(nav["dr_north_m"]).any():
        ax.plot(nav["dr_east_m"], nav["dr_north_m"], "C2--", lw=0.8, label="DVL-only DR")
    fixes = usbl_fixes(nav)
    if fixes.t.size:
        ax.plot(fixes.east_m, fixes.north_m, "C3.", ms=3, label="USBL fixes")
    ax.plot(tr.east_m[:1], tr.north_m[:1], "ko", ms=6, label="start")
    ax.set_xlabel("east (m)")
    ax.set_ylabel("north (m)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    ax.set_title(_title(ev, "Trajectory"))
    return _save(plt, fig, path)


def plot_position_error(plt: Any, ev: Evaluation, nav: Table, path: str) -> str:
    """Horizontal position error against time (fig. 9-10), with both baselines."""
    fig, ax = plt.subplots(figsize=(8, 4))
    t, err = position_errors(ev.track, nav["t"], nav["north_m"], nav["east_m"])
    ax.plot(t, err, "C0-", lw=1.0, label="navd")
    td, errd = position_errors(ev.track, nav["t"], nav["dr_north_m"], nav["dr_east_m"])
    if errd.size:
        ax.plot(td, errd, "C2--", lw=0.8, label="DVL-only DR")
    tu, erru = usbl_errors(ev.track, nav)
    if erru.size:
        ax.plot(tu, erru, "C3.", ms=2, label="raw USBL")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("position error (m)")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    m = ev.solution.position.mean_position_error_m
    ax.set_title(_title(ev, f"Position error (mean {m:.2f} m)"))
    return _save(plt, fig, path)


def plot_velocity_error(plt: Any, ev: Evaluation, nav: Table, path: str) -> str:
    """Horizontal velocity error magnitude against time (fig. 11-12)."""
    fig, ax = plt.subplots(figsize=(8, 4))
    t, err = velocity_errors(ev.track, nav["t"], nav["vn_m_s"], nav["ve_m_s"])
    ax.plot(t, err, "C0-", lw=0.8)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("velocity error (m/s)")
    ax.grid(True, alpha=0.3)
    m = ev.solution.mean_velocity_error_mps
    ax.set_title(_title(ev, f"Velocity error (mean {m:.3f} m/s)"))
    return _save(plt, fig, path)


def plot_yaw_error(plt: Any, ev: Evaluation, nav: Table, path: str) -> str:
    """Signed yaw error against time (fig. 13-14)."""
    fig, ax = plt.subplots(figsize=(8, 4))
    t, err = yaw_errors(ev.track, nav["t"], nav["yaw_deg"])
    ax.plot(t, err, "C0-", lw=0.8)
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("yaw error (deg)")
    ax.grid(True, alpha=0.3)
    m = ev.solution.mean_yaw_error_deg
    ax.set_title(_title(ev, f"Yaw error (mean |error| {m:.2f}°)"))
    return _save(plt, fig, path)


_PLOTTERS = {
    "trajectory": plot_trajectory,
    "position_error": plot_position_error,
    "velocity_error": plot_velocity_error,
    "yaw_error": plot_yaw_error,
}


def write_plots(ev: Evaluation, nav: Table, out_dir: str) -> list[str]:
    """Write every figure of ``FIGURES`` as PNG into ``out_dir`` (created if needed).

    Returns:
        the paths written.
    """
    os.makedirs(out_dir, exist_ok=True)
    plt = _pyplot()
    return [_PLOTTERS[name](plt, ev, nav, os.path.join(out_dir, fname))
            for name, fname in FIGURES.items()]
