"""Accuracy of both modes on the project simulator (``navd.sim``): used by the slow
tests and runnable as a script (``python -m tests.fusion.evalsim rectangle 1``)."""

from __future__ import annotations

import math
import sys
import time
from typing import Any

import numpy as np

from navd.fusion import FusionConfig, Navigator, NavSolution


def run_nav(res: Any, mode: str, cfg: FusionConfig | None = None, rate_hz: float = 50.0,
            ) -> tuple[list[NavSolution], float]:
    """Replay a ``navd.sim`` result through a Navigator; returns solutions and CPU seconds."""
    sc = res.scenario
    nav = Navigator(cfg or FusionConfig(), mode,
                    (sc.origin.lat_deg, sc.origin.lon_deg, sc.origin.alt_m))
    ms = res.measurements
    t_end = float(res.truth.t[-1])
    out: list[NavSolution] = []
    i, n, k = 0, len(ms), 1
    t0 = time.process_time()
    while k / rate_hz <= t_end:
        ts = k / rate_hz
        while i < n and ms[i].t_rx <= ts:
            nav.add(ms[i])
            i += 1
        out.append(nav.step(ts))
        k += 1
    return out, time.process_time() - t0


def metrics(res: Any, sols: list[NavSolution], t_min: float = 60.0) -> dict[str, float]:
    """Mean/max position error, mean |yaw error| (deg), raw-USBL and DVL-only errors."""
    tr = res.truth
    ts = np.array([s.t for s in sols])
    m = ts >= t_min
    tn = np.interp(ts, tr.t, tr.north_m)
    te = np.interp(ts, tr.t, tr.east_m)
    ty = np.interp(ts, tr.t, np.unwrap(np.radians(tr.yaw_deg)))
    n = np.array([s.north_m for s in sols])
    e = np.array([s.east_m for s in sols])
    err = np.hypot(n - tn, e - te)[m]
    yaw = np.radians([s.yaw_deg for s in sols])
    dy = np.degrees(np.abs((yaw - ty + math.pi) % (2 * math.pi) - math.pi))[m]
    drn = np.array([s.dr_north_m for s in sols])
    dre = np.array([s.dr_east_m for s in sols])
    dr = np.hypot(drn - tn, dre - te)[m]
    fixes = {s.usbl_fix for s in sols if s.usbl_fix is not None}
    fx = np.array(sorted(fixes))
    fm = fx[:, 0] >= t_min
    ue = np.hypot(fx[fm, 1] - np.interp(fx[fm, 0], tr.t, tr.north_m),
                  fx[fm, 2] - np.interp(fx[fm, 0], tr.t, tr.east_m))
    return {"mean": float(err.mean()), "max": float(err.max()), "yaw": float(dy.mean()),
            "usbl_mean": float(ue.mean()), "usbl_max": float(ue.max()),
            "dr_mean": float(np.nanmean(dr)), "dr_max": float(np.nanmax(dr))}


def main(argv: list[str]) -> None:
    """Print the metrics of both modes for a scenario and seeds."""
    from navd.sim import load_scenario, simulate

    name = argv[0] if argv else "rectangle"
    seeds = [int(s) for s in argv[1:]] or [1]
    for seed in seeds:
        res = simulate(load_scenario(name), seed=seed)
        for mode in ("paper", "enhanced"):
            sols, cpu = run_nav(res, mode)
            mt = metrics(res, sols)
            last = sols[-1]
            print(f"{name} seed={seed} {mode:8s} cpu={cpu:5.2f}s "
                  + " ".join(f"{k}={v:.3f}" for k, v in mt.items())
                  + f" bias={last.heading_bias_deg} k={last.dvl_scale}"
                  + f" usbl={last.sensors['usbl']} dvl={last.sensors['dvl']}")


if __name__ == "__main__":
    main(sys.argv[1:])
