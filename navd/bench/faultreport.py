"""The fault run's figures: per fault survived / reconnect / gaps / flags, bytes lost, accuracy.

* **Reconnect time** (link faults): the first device byte the daemon recorded on
  that stream after the device came back (raw-log DATA records, rx, on the
  shared host ``CLOCK_MONOTONIC``) minus the moment it came back.
* **Gaps**: the longest interval between consecutive JSON epochs, by the
  daemon's own emission time (its ``t_emit`` counter: immune to the bench's
  scheduling; epochs the bench missed are interpolated by ``seq``) and by
  arrival; and between
  NMEA GGA sentences by arrival. Limit: two output periods, judged on the gap
  *net of machine stalls*: the part of each interval during which the bench's
  real-time probe (``navd.bench.stallprobe``) saw the whole machine stopped is
  not the daemon's doing and is subtracted (the raw figure is reported beside).
  Without a real-time probe (not root) the raw gaps are judged.
* **Recovered**: seconds from the end of the fault (or the device's return)
  until the sensor's state in the JSON feed is ``valid`` again (recorder: its
  state ``recording``).
* **Bytes lost** per device: bytes the device wrote (its own and injected)
  minus those the kernel discarded at an unplug (unread when the pty closed,
  ``discarded_at_close``), minus the bytes in the raw log, minus those the daemon
  counted as not recorded (disk full: ``<dev>_bytes_unrecorded``). Bytes the device
  had to send while nobody could read (unplugged, server down) are never
  written: they are ``unreadable`` and shown apart.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from navd import rawlog
from navd.bench.faults import FAULTS, FaultRecord
from navd.bench.stallprobe import Stalls
from navd.fusion.solution import NavFlags

STREAMS = {"imu": 0, "dvl": 1, "usbl": 2}
RECONNECT_LIMIT_S = 2.0
RECOVERY_LIMIT_S = 10.0
ACCURACY_RATIO_LIMIT = 1.5
_STATE_COL = {"imu": 1, "dvl": 2, "usbl": 3, "recorder": 4}


def read_rawlogs(directory: Path) -> dict[str, Any]:
    """Per stream: rx bytes, rx record times; and the reader stats over every file
    (streamed: a soak's logs hold millions of records)."""
    rx = {n: 0 for n in STREAMS}
    times: dict[str, list[float]] = {n: [] for n in STREAMS}
    names = {v: k for k, v in STREAMS.items()}
    corrupt = torn = files = 0
    data = rawlog.RecordKind.DATA
    for f in sorted(p for p in Path(directory).glob("*.rawlog")):
        reader = rawlog.RawLogReader()
        files += 1
        with open(f, "rb") as fh:
            while chunk := fh.read(1 << 20):
                for r in reader.feed(chunk):
                    if r.kind == data and not r.flags & rawlog.FLAG_TX and r.stream in names:
                        n = names[r.stream]
                        rx[n] += len(r.payload)
                        times[n].append(r.t_ns * 1e-9)
        reader.close()
        corrupt += reader.stats.corrupt_records
        torn += reader.stats.truncated_tail_bytes
    return {"rx_bytes": rx, "rx_times": {n: np.sort(np.asarray(t)) for n, t in times.items()},
            "files": files, "corrupt_records": corrupt, "torn_tail_bytes": torn}


def _max_gap(t: np.ndarray, lo: float, hi: float, stalls: Stalls | None = None
             ) -> float | None:
    """Longest interval between consecutive times, over the samples in [lo, hi]; with
    ``stalls``, each interval less the machine stalls inside it."""
    g = _gap_at(t, lo, hi, stalls)
    return None if g is None else g[0]


def _gap_at(t: np.ndarray, lo: float, hi: float, stalls: Stalls | None = None
            ) -> tuple[float, float] | None:
    """(longest interval, the time it started) over the samples in [lo, hi] (net of
    ``stalls`` if given)."""
    sel = t[(t >= lo) & (t <= hi)]
    if sel.size < 2:
        return None
    d = np.diff(sel)
    if stalls is not None:
        for i in np.flatnonzero(d > 0.005):
            d[i] -= stalls.overlap(float(sel[i]), float(sel[i + 1]))
    i = int(np.argmax(d))
    return float(d[i]), float(sel[i])


def daemon_times(j: Any) -> np.ndarray:
    """The JSON epochs' daemon times, with each epoch the bench missed (a ``seq`` skipped:
    sent by the daemon, lost on the way or by a busy bench) filled in by interpolation:
    the daemon's gaps are what it did not send, not what the bench did not hear."""
    t = np.asarray(j.t_emit, dtype=float)
    if t.size != len(j.t) or not np.all(np.isfinite(t)):
        t = np.asarray(j.t, dtype=float)  # a daemon without the t_emit counter
    seq = np.asarray(j.seq, dtype=float)
    if t.size < 2 or seq.size != t.size or np.all(np.diff(seq) == 1):
        return t
    full = np.arange(seq[0], seq[-1] + 1)
    return np.interp(full, seq, t)


def gaps(run: Any, lo: float, hi: float) -> dict[str, float | None]:
    """Longest JSON (daemon time, arrival) and NMEA GGA (arrival) gaps in [lo, hi], s,
    raw and net of machine stalls (``*_net_s``; the raw ones if no real-time probe ran)."""
    j, n = run.listener.json, run.listener.nmea
    t_daemon = daemon_times(j)
    t_recv = np.asarray(j.t_recv, dtype=float)
    gga = np.asarray([t for t, k in zip(n.t_recv, n.kinds, strict=True) if k == "GGA"])
    stalls = getattr(run, "stalls", None)
    if stalls is None or not stalls.realtime:
        stalls = Stalls()
    return {"json_s": _max_gap(t_daemon, lo, hi), "json_recv_s": _max_gap(t_recv, lo, hi),
            "nmea_s": _max_gap(gga, lo, hi) if gga.size else None,
            "json_net_s": _max_gap(t_daemon, lo, hi, stalls),
            "nmea_net_s": _max_gap(gga, lo, hi, stalls) if gga.size else None,
            "stall_s": stalls.longest(lo, hi)}


def _gaps_ok(g: dict[str, float | None], periods: dict[str, float]) -> bool:
    """Net JSON and NMEA gaps within two output periods."""
    js, ns = g["json_net_s"], g["nmea_net_s"]
    return (js is not None and js <= 2 * periods["json"]
            and (ns is None or ns <= 2 * periods["nmea"]))


def _ms(x: float | None) -> float | None:
    return None if x is None else x * 1e3


def _flag_names(bits: int) -> list[str]:
    return [f.name for f in NavFlags if f.value and bits & f.value and f.name]


def _fault_row(run: Any, rec: FaultRecord, logs: dict[str, Any], periods: dict[str, float],
               next_start: float) -> dict[str, Any]:
    j = run.listener.json
    t_recv = np.asarray(j.t_recv, dtype=float)
    health = list(j.health)
    kind = FAULTS[rec.spec.kind]
    row: dict[str, Any] = {"kind": rec.spec.kind, "device": rec.device,
                           "at_s": rec.spec.at_s, "duration_s": rec.spec.duration_s,
                           "injected_bytes": rec.injected_bytes, **rec.details}
    if rec.error:
        row["error"] = rec.error
    skipped = "skipped" in rec.details
    end = rec.t_back if rec.t_back is not None else rec.t_end
    row["reconnect_s"] = None
    if kind.link and rec.t_back is not None and rec.device in STREAMS:
        rt = logs["rx_times"][rec.device]
        k = int(np.searchsorted(rt, rec.t_back, side="right"))
        row["reconnect_s"] = float(rt[k] - rec.t_back) if k < rt.size else None
    # flags raised during the fault and its aftermath that were clear just before it
    i0 = int(np.searchsorted(t_recv, rec.t_start))
    i1 = int(np.searchsorted(t_recv, min(next_start, end + RECOVERY_LIMIT_S)))
    before = health[i0 - 1][0] if i0 > 0 and health else 0
    raised = 0
    for h in health[i0:i1]:
        raised |= h[0] & ~before
    row["flags_raised"] = _flag_names(raised)
    cov = [h[5] for h in health[i0:i1] if math.isfinite(h[5])]
    row["max_pos_var_m2"] = max(cov) if cov else None
    # recovery: first epoch after `end` with the sensor valid again
    col = _STATE_COL.get(rec.device)
    want = "recording" if rec.device == "recorder" else "valid"
    row["recovered_s"] = None
    if col is not None:
        k0 = int(np.searchsorted(t_recv, end))
        for k in range(k0, min(len(health), k0 + int(RECOVERY_LIMIT_S * 200))):
            if health[k][col] == want:
                row["recovered_s"] = max(0.0, float(t_recv[k] - end))
                break
            if t_recv[k] - end > RECOVERY_LIMIT_S:
                break
    g = gaps(run, rec.t_start, min(next_start, end + 3.0))
    row["max_gap_json_ms"], row["max_gap_nmea_ms"] = _ms(g["json_s"]), _ms(g["nmea_s"])
    row["max_net_gap_json_ms"] = _ms(g["json_net_s"])
    row["max_net_gap_nmea_ms"] = _ms(g["nmea_net_s"])
    row["machine_stall_ms"] = _ms(g["stall_s"])
    ok_gap = _gaps_ok(g, periods)
    ok_rc = not kind.link or (row["reconnect_s"] is not None
                              and row["reconnect_s"] <= RECONNECT_LIMIT_S)
    ok_rec = col is None or row["recovered_s"] is not None
    row["daemon_alive"] = rec.details.get("daemon_alive", True)
    row["why"] = why = _why_not(row, rec, ok_gap, ok_rc, ok_rec or skipped, periods)
    row["survived"] = not why
    return row


def _why_not(row: dict[str, Any], rec: FaultRecord, ok_gap: bool, ok_rc: bool, ok_rec: bool,
             periods: dict[str, float]) -> list[str]:
    """The survival criteria a fault's row failed, in words (empty: survived)."""
    why = []
    if rec.error:
        why.append(f"injection failed: {rec.error}")
    if not row["daemon_alive"]:
        why.append("the daemon exited")
    if not ok_gap:
        why.append(f"output gap JSON {_f(row['max_net_gap_json_ms'])} / NMEA "
                   f"{_f(row['max_net_gap_nmea_ms'])} ms net (limits "
                   f"{2e3 * periods['json']:.0f} / {2e3 * periods['nmea']:.0f})")
    if not ok_rc:
        rc = row["reconnect_s"]
        why.append("no byte after the device came back" if rc is None else
                   f"reconnect {rc:.2f} s (limit {RECONNECT_LIMIT_S:g})")
    if not ok_rec:
        why.append(f"{rec.device} not back to normal within {RECOVERY_LIMIT_S:g} s")
    return why


def _at(run: Any, lo: float, hi: float) -> float | None:
    g = _gap_at(daemon_times(run.listener.json), lo, hi)
    return None if g is None else round(g[1] - run.clock.w0, 2)


def _missed(j: Any) -> int:
    seq = np.asarray(j.seq, dtype=np.int64)
    return int(seq[-1] - seq[0] + 1 - seq.size) if seq.size else 0


def _bytes(run: Any, logs: dict[str, Any]) -> dict[str, Any]:
    counters = (run.listener.json.last or {}).get("counters") or {}
    final = getattr(run, "final_devices", None) or {}
    out = {}
    for name, dev in run.devices.items():
        st = dev.port.stats
        recorded = logs["rx_bytes"][name]
        # the daemon's own final figures if it logged them (they include what it read
        # after its last JSON epoch), else that epoch's counters
        last = final.get(name) if isinstance(final.get(name), dict) else {
            "bytes_unrecorded": counters.get(f"{name}_bytes_unrecorded"),
            "bytes_rx": counters.get(f"{name}_bytes_rx")}
        unrecorded = int(last.get("bytes_unrecorded") or 0)
        read = int(last.get("bytes_rx") or 0)
        out[name] = {
            "written": st.bytes_written, "device": st.device_bytes, "injected": st.injected,
            "discarded_at_close": st.discarded_at_close, "daemon_read": read,
            "recorded": recorded, "unrecorded_disk_full": unrecorded,
            "unreadable_while_unplugged": st.dropped_unconnected + st.dropped_overflow,
            "lost": st.bytes_written - st.discarded_at_close - recorded - unrecorded,
        }
    return out


def fault_report(run: Any, records: list[FaultRecord], baseline: dict[str, Any] | None
                 ) -> dict[str, Any]:
    """The ``faults`` section of the report (see the module docstring)."""
    opts, clock = run.options, run.clock
    logs = read_rawlogs(run.recorder_dir)
    periods = {"json": 1.0 / (opts.json_hz or opts.loop_hz), "nmea": 1.0 / opts.nmea_hz}
    rows = []
    for i, rec in enumerate(records):
        nxt = records[i + 1].t_start if i + 1 < len(records) else math.inf
        rows.append(_fault_row(run, rec, logs, periods, nxt))
    assert clock.w0 is not None
    lo = clock.w0 + 1.0
    hi = run.samples[-1].t if run.samples else math.inf
    g = gaps(run, lo, hi)
    acc = run.report.get("accuracy", {}).get("mean_position_error_m")
    base = (baseline or {}).get("accuracy", {}).get("mean_position_error_m")
    ratio = acc / base if acc is not None and base else None
    by = _bytes(run, logs)
    summary = {
        "faults": len(rows), "survived": sum(r["survived"] for r in rows),
        "all_survived": all(r["survived"] for r in rows),
        "bytes_lost": sum(b["lost"] for b in by.values()),
        "max_gap_json_ms": _ms(g["json_s"]), "max_gap_json_recv_ms": _ms(g["json_recv_s"]),
        "max_gap_nmea_ms": _ms(g["nmea_s"]),
        "max_net_gap_json_ms": _ms(g["json_net_s"]), "max_net_gap_nmea_ms": _ms(g["nmea_net_s"]),
        "machine": run.stalls.summary() if getattr(run, "stalls", None) else None,
        "max_gap_json_at_s": _at(run, lo, hi),
        "gap_limit_json_ms": 2e3 * periods["json"], "gap_limit_nmea_ms": 2e3 * periods["nmea"],
        "mean_position_error_m": acc, "baseline_mean_position_error_m": base,
        "error_ratio": ratio, "error_ratio_limit": ACCURACY_RATIO_LIMIT,
        "json_missed_by_bench": _missed(run.listener.json),
        "json_unparsed": run.listener.json.bad,
        "rawlog_files": logs["files"], "rawlog_corrupt_records": logs["corrupt_records"],
    }
    summary["gaps_ok"] = _gaps_ok(g, periods)
    summary["accuracy_ok"] = None if ratio is None else bool(ratio <= ACCURACY_RATIO_LIMIT)
    summary["ok"] = bool(summary["all_survived"] and summary["bytes_lost"] == 0
                         and summary["gaps_ok"] and summary["accuracy_ok"] is not False)
    return {"rows": rows, "bytes": by, "summary": summary, "daemon_counters": {
        k: v for k, v in ((run.listener.json.last or {}).get("counters") or {}).items()
        if any(s in k for s in ("rejected", "errors", "skipped", "unrecorded", "connects",
                                "tasks", "dropped", "recorder", "gc_", "loop_"))}}


def _f(x: Any, spec: str = ".0f", none: str = "-") -> str:
    if x is None:
        return none
    if isinstance(x, bool):
        return "yes" if x else "NO"
    if isinstance(x, float):
        return format(x, spec)
    return str(x)


def _stall_line(m: dict[str, Any] | None) -> str:
    if not m or not m.get("probe_ran"):
        return "not measured (the probe did not run): raw gaps judged"
    if not m["realtime"]:
        kind = "probe WITHOUT real-time priority: contention included, raw gaps judged"
    else:
        kind = "real-time probe: the whole machine stopped, every process waited"
    return (f"{m['stalls_over_10ms']} over 10 ms, {m['stalls_over_40ms']} over 40 ms, longest "
            f"{m['longest_ms']:.0f} ms ({kind})")


def fault_table(f: dict[str, Any]) -> str:
    """The fault section as text."""
    s = f["summary"]
    lines = ["faults (times: wall s after simulated t=0; gaps: longest output interval in the "
             "fault window; reconnect: first byte received after the device came back)",
             f"  {'fault':18s} {'at':>5s} {'dur':>4s}  {'survived':8s} {'reconn':>7s} "
             f"{'recov':>6s} {'gapJSON':>8s} {'(net)':>6s} {'gapNMEA':>8s} {'(net)':>6s} "
             f"{'stall':>6s}  flags raised / notes"]
    for r in f["rows"]:
        notes = ",".join(r["flags_raised"]) or "-"
        for key in ("skipped", "error", "offset_ne_m", "unread_at_close", "ballast_kb"):
            if key in r and r[key] not in (None, 0):
                notes += f"  {key}={r[key]}"
        if r.get("why"):
            notes += "  NOT SURVIVED: " + "; ".join(r["why"])
        lines.append(
            f"  {r['kind']:18s} {r['at_s']:5.0f} {r['duration_s']:4.1f}  "
            f"{_f(r['survived']):8s} {_f(r['reconnect_s'], '.3f'):>7s} "
            f"{_f(r['recovered_s'], '.2f'):>6s} {_f(r['max_gap_json_ms']):>6s}ms "
            f"{_f(r['max_net_gap_json_ms']):>6s} {_f(r['max_gap_nmea_ms']):>6s}ms "
            f"{_f(r['max_net_gap_nmea_ms']):>6s} {_f(r['machine_stall_ms']):>4s}ms  {notes}")
    lines += ["", "bytes per device (lost = written - discarded at unplug - recorded - "
              "not recorded while the disk was full)",
              f"  {'dev':5s} {'written':>9s} {'injected':>9s} {'read':>9s} {'recorded':>9s} "
              f"{'diskfull':>8s} {'discard':>7s} {'unreadable':>10s} {'LOST':>5s}"]
    for name, b in f["bytes"].items():
        lines.append(f"  {name:5s} {b['written']:9d} {b['injected']:9d} {b['daemon_read']:9d} "
                     f"{b['recorded']:9d} {b['unrecorded_disk_full']:8d} "
                     f"{b['discarded_at_close']:7d} {b['unreadable_while_unplugged']:10d} "
                     f"{b['lost']:5d}")
    lines += ["", "verdict",
              f"  faults survived       {s['survived']}/{s['faults']}",
              f"  bytes lost            {s['bytes_lost']}",
              f"  longest output gap    JSON {_f(s['max_net_gap_json_ms'])} ms net of machine "
              f"stalls (raw {_f(s['max_gap_json_ms'])} ms, by arrival "
              f"{_f(s['max_gap_json_recv_ms'])} ms, at {_f(s.get('max_gap_json_at_s'), '.1f')} s;"
              f" limit {s['gap_limit_json_ms']:.0f}), NMEA {_f(s['max_net_gap_nmea_ms'])} ms net "
              f"(raw {_f(s['max_gap_nmea_ms'])} ms; limit {s['gap_limit_nmea_ms']:.0f})",
              f"  machine stalls        {_stall_line(s.get('machine'))}",
              f"  mean position error   {_f(s['mean_position_error_m'], '.2f')} m with faults, "
              f"{_f(s['baseline_mean_position_error_m'], '.2f')} m without: ratio "
              f"{_f(s['error_ratio'], '.2f')} (limit {s['error_ratio_limit']:g})",
              f"  raw log               {s['rawlog_files']} files, "
              f"{s['rawlog_corrupt_records']} corrupt records",
              f"  overall               {'OK' if s['ok'] else 'FAILED'}"]
    return "\n".join(lines)
