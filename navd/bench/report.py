"""The bench's figures: accuracy against truth, output rates, DVL-to-output latency, CPU, memory.

Accuracy uses the evaluation metrics (``navd.evaluation.metrics``) on the JSON
epochs, each placed in simulated time through the bench's time map (the JSON
``t`` is host monotonic, the same clock the bench paced the devices on).

Latency: for each DVL report, from the moment the bench wrote its last byte to
the arrival of the first JSON datagram whose ``dvl_last_rx`` counter is at or
after that moment (the first output that used it).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from navd.bench.clock import SimClock
from navd.bench.outputs import JsonEpochs, NmeaSentences
from navd.bench.stallprobe import Stalls
from navd.evaluation.metrics import TruthTrack, position_metrics, velocity_errors, yaw_errors
from navd.sim.truth import Truth

#: the issue's targets: CPU % of one core, RSS MB, p99 latency = loop period + 5 ms
CPU_TARGET_PCT = 3.0
RSS_TARGET_MB = 80.0
LATENCY_MARGIN_MS = 5.0


def _f(x: float) -> float | None:
    return float(x) if x is not None and math.isfinite(x) else None


def accuracy(truth: Truth, epochs: JsonEpochs, clock: SimClock,
             window: tuple[float, float] | None = None) -> dict[str, Any]:
    """Mean/max/final position error, mean velocity and yaw error of the JSON epochs.

    Args:
        truth: the simulator's truth (simulated time).
        epochs: the JSON epochs the bench received.
        clock: the time map (host monotonic -> simulated time).
        window: simulated-time span to evaluate (default: the truth's span).
    """
    if not len(epochs) or clock.w0 is None:
        return {"n_epochs": 0}
    t = (np.asarray(epochs.t, dtype=float) - clock.w0) * clock.k
    v = np.asarray(epochs.values, dtype=float).reshape(-1, 5)
    track = TruthTrack(truth.t, truth.north_m, truth.east_m, truth.vn_m_s, truth.ve_m_s,
                       truth.yaw_deg)
    lo, hi = window or track.span
    keep = (t >= lo) & (t <= hi)
    t, v = t[keep], v[keep]
    pos = position_metrics(track, t, v[:, 0], v[:, 1])
    _, verr = velocity_errors(track, t, v[:, 2], v[:, 3])
    _, yerr = yaw_errors(track, t, v[:, 4])
    return {"n_epochs": pos.n_samples,
            "mean_position_error_m": _f(pos.mean_position_error_m),
            "max_position_error_m": _f(pos.max_position_error_m),
            "final_position_error_m": _f(pos.final_position_error_m),
            "distance_m": _f(pos.distance_m),
            "mean_velocity_error_mps": _f(float(np.mean(verr))) if verr.size else None,
            "mean_yaw_error_deg": _f(float(np.mean(np.abs(yerr)))) if yerr.size else None}


def latencies_ms(writes: list[float], epochs: JsonEpochs, window: tuple[float, float],
                 sent: bool = False, stalls: Stalls | None = None) -> np.ndarray:
    """DVL write -> first JSON output using it, ms, for writes inside ``window`` (host time).

    To its arrival at the bench by default; with ``sent``, to the moment the daemon sent
    it (its ``t_emit`` counter), less the machine stalls of ``stalls`` in between (the
    daemon's own share: ``navd.bench.stallprobe``).
    """
    w = np.asarray([x for x in writes if window[0] <= x <= window[1]], dtype=float)
    if not w.size or not len(epochs):
        return np.empty(0)
    rx = np.asarray(epochs.dvl_last_rx, dtype=float)
    out = np.asarray(epochs.t_emit if sent else epochs.t_recv, dtype=float)
    rx = np.fmax.accumulate(np.where(np.isfinite(rx), rx, -np.inf))
    j = np.searchsorted(rx, w, side="left")  # first epoch with dvl_last_rx >= write time
    ok = (j < len(rx))
    ok[ok] &= np.isfinite(out[j[ok]])
    lat = out[j[ok]] - w[ok]
    if stalls is not None:
        lat = lat - np.array([stalls.overlap(a, a + d) for a, d in zip(w[ok], lat, strict=True)])
    return lat * 1e3


def percentiles(x: np.ndarray) -> dict[str, Any]:
    """p50/p95/p99/max and the count (``None`` when empty)."""
    if not x.size:
        return {"n": 0, "p50": None, "p95": None, "p99": None, "max": None}
    p50, p95, p99 = np.percentile(x, [50, 95, 99])
    return {"n": int(x.size), "p50": float(p50), "p95": float(p95), "p99": float(p99),
            "max": float(np.max(x))}


def rates(nmea: NmeaSentences, epochs: JsonEpochs, window: tuple[float, float]
          ) -> dict[str, Any]:
    """NMEA sentences/s by type and JSON epochs/s inside ``window`` (host time): all
    of them, and those sent on the rate grid (the others went for an aiding epoch)."""
    lo, hi = window
    span = hi - lo
    if span <= 0:
        return {"nmea_hz": {}, "json_hz": None, "json_grid_hz": None}
    by: dict[str, int] = {}
    for t, kind in zip(nmea.t_recv, nmea.kinds, strict=True):
        if lo <= t < hi:
            by[kind] = by.get(kind, 0) + 1
    t_recv = np.asarray(epochs.t_recv)
    inside = (t_recv >= lo) & (t_recv < hi)
    n_json = int(np.count_nonzero(inside))
    n_grid = int(np.count_nonzero(inside & np.asarray(epochs.on_grid, dtype=bool)))
    return {"nmea_hz": {k: by[k] / span for k in sorted(by)}, "json_hz": n_json / span,
            "json_grid_hz": n_grid / span}


def targets(report: dict[str, Any], loop_hz: float) -> dict[str, Any]:
    """Each target with its measured value and whether it was met."""
    d, lat = report["daemon"], report.get("latency_net_ms") or report["latency_ms"]
    basis = "sent, net of machine stalls"
    if not lat.get("n"):  # no real-time probe (or no t_emit): by arrival
        lat, basis = report["latency_ms"], "arrival at the bench"
    lat_limit = 1e3 / loop_hz + LATENCY_MARGIN_MS

    def check(value: float | None, limit: float) -> dict[str, Any]:
        return {"value": value, "limit": limit,
                "ok": None if value is None else bool(value <= limit)}

    cpu, cpu_basis = d.get("cpu_net_percent"), "net of machine stalls charged to it"
    if cpu is None:
        cpu, cpu_basis = d.get("cpu_percent"), "as the kernel counts it"
    return {"cpu_percent": {**check(cpu, CPU_TARGET_PCT), "basis": cpu_basis},
            "vmrss_mb": check(d.get("vmrss_mb"), RSS_TARGET_MB),
            "latency_p99_ms": {**check(lat.get("p99"), lat_limit), "basis": basis}}


def _fmt(x: Any, spec: str = ".2f") -> str:
    if x is None:
        return "-"
    if isinstance(x, float):
        return format(x, spec)
    return str(x)


def table(r: dict[str, Any]) -> str:
    """The report as readable text."""
    a, lat, d, rt = r["accuracy"], r["latency_ms"], r["daemon"], r["rates"]
    lines = [f"navd bench: scenario {r['scenario']} (usbl {r['usbl_mode']}), seed {r['seed']}, "
             f"mode {r['mode']}, {r['duration_s']:.0f} s at time scale {r['time_scale']:g} "
             f"({r['sim_duration_s']:.0f} s simulated)", ""]
    lines += ["accuracy (JSON epochs vs truth)",
              f"  epochs               {a.get('n_epochs', 0)}",
              f"  mean position error  {_fmt(a.get('mean_position_error_m'))} m",
              f"  max position error   {_fmt(a.get('max_position_error_m'))} m",
              f"  final position error {_fmt(a.get('final_position_error_m'))} m"
              f"  (distance {_fmt(a.get('distance_m'), '.0f')} m)",
              f"  mean velocity error  {_fmt(a.get('mean_velocity_error_mps'), '.3f')} m/s",
              f"  mean yaw error       {_fmt(a.get('mean_yaw_error_deg'))} deg"]
    if r["time_scale"] != 1:
        lines.append("  (time scale != 1: the daemon's physics no longer matches its clock; "
                     "accuracy is indicative only)")
    nmea = ", ".join(f"{k} {v:.1f}" for k, v in rt["nmea_hz"].items()) or "-"
    lines += ["", "output rates (per second)", f"  NMEA  {nmea}",
              f"  JSON  {_fmt(rt['json_hz'], '.1f')} epochs ({_fmt(rt.get('json_grid_hz'), '.1f')}"
              " on the rate grid, the others at epochs that used a DVL report or USBL fix)",
              f"  NMEA parse failures {r['nmea_parse_failures']} "
              f"of {r['nmea_sentences']} sentences"]
    lines += ["", f"latency DVL report -> JSON output (ms, n={lat['n']})",
              f"  by arrival at the bench   p50 {_fmt(lat['p50'])}  p95 {_fmt(lat['p95'])}  "
              f"p99 {_fmt(lat['p99'])}  max {_fmt(lat['max'])}"]
    net = r.get("latency_net_ms") or {}
    if net.get("n"):
        lines.append(f"  sent, net of machine stalls p50 {_fmt(net['p50'])}  p95 "
                     f"{_fmt(net['p95'])}  p99 {_fmt(net['p99'])}  max {_fmt(net['max'])}")
    lines += ["", "daemon",
              f"  CPU      {_fmt(d.get('cpu_percent'))} % of one core "
              f"(user {_fmt(d.get('cpu_user_percent'))} %, over "
              f"{_fmt(d.get('cpu_window_s'), '.1f')} s after start-up); "
              f"{_fmt(d.get('cpu_net_percent'))} % net of machine stalls it was charged for",
              f"  floor    {_fmt(d.get('idle_loop_cpu_percent'))} % for an empty asyncio loop "
              f"ticking at the loop rate on the same CPU over the same span (what waking "
              f"{r['loop_hz']:g} times a second costs here before any work)",
              f"  VmRSS    {_fmt(d.get('vmrss_mb'), '.1f')} MB   "
              f"VmHWM {_fmt(d.get('vmhwm_mb'), '.1f')} MB",
              f"  exit     {d.get('exit_code')} after SIGTERM "
              f"({_fmt(d.get('stop_s'), '.2f')} s)",
              f"  python   {d.get('python', '-')}"]
    m = r.get("machine") or {}
    if m.get("probe_ran"):
        cpus = m.get("daemon_cpus") or []
        where = (f"daemon alone on CPU {','.join(map(str, cpus))}, the simulated devices on the "
                 "others; " if cpus else "")
        lines += ["", f"machine ({where}a probe that sleeps 2 ms at a time"
                  f"{', real-time priority' if m['realtime'] else ', normal priority'}"
                  f"{' on the daemon' + chr(39) + 's CPU' if cpus else ''}: "
                  "stalls are wake-ups that came late, for every process there)",
                  f"  stalls   {m['stalls_over_10ms']} over 10 ms, {m['stalls_over_40ms']} over "
                  f"40 ms, longest {_fmt(m['longest_ms'], '.0f')} ms"]
    lines += ["", "devices (bytes written; read = the daemon's <dev>_bytes_rx counter; dropped = "
              "written while no reader, e.g. the power-on WakeUp)"]
    for name, dev in r["devices"].items():
        rx = r.get("daemon_bytes_rx", {}).get(name)
        dropped = dev["dropped_unconnected"] + dev["dropped_overflow"]
        lines.append(f"  {name:5s} wrote {dev['bytes_written']:>9d}   daemon read "
                     f"{_fmt(rx):>9s}   dropped {dropped}   connects {dev['connects']}")
    lines += ["", "targets"]
    for name, t in r["targets"].items():
        verdict = {True: "OK", False: "MISSED", None: "n/a"}[t["ok"]]
        basis = f"   ({t['basis']})" if t.get("basis") else ""
        lines.append(f"  {name:15s} {_fmt(t['value']):>8s} <= {t['limit']:g}   {verdict}{basis}")
    return "\n".join(lines)
