"""Write a simulated run to a directory: ``truth.csv``, ``scenario.yaml``, ``raw.navdlog``.

Outputs depend only on the scenario and the seed (no dates, hosts or versions),
so the same inputs give byte-identical files.
"""

from __future__ import annotations

import io
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from navd import rawlog
from navd.sim import SimResult
from navd.sim.devices import Frames, dvl_frames, imu_frames, usbl_frames
from navd.sim.link import chunk_stream
from navd.sim.noise import streams
from navd.sim.scenario import dump_yaml
from navd.sim.truth import TRUTH_COLUMNS

#: (stream id, name, protocol, transport) of the raw log's streams.
STREAMS = ((0, "imu", "xsens", "serial"), (1, "dvl", "waterlinked", "tcp"),
           (2, "usbl", "seatrac", "serial"))
_FMT = ",".join(["%.3f"] + ["%.4f"] * 3 + ["%.9f"] * 2 + ["%.5f"] * 6 + ["%.4f"] * 3)


@dataclass(frozen=True, slots=True)
class RunFiles:
    """Paths written, and record counts per stream."""

    truth_csv: Path
    scenario_yaml: Path
    raw_log: Path
    records: dict[str, int]


def truth_csv_text(res: SimResult) -> str:
    """``truth.csv``: ``#`` header (scenario, seed, origin) then one row per IMU epoch."""
    o = res.scenario.origin
    head = [f"# navd simulate truth: scenario={res.scenario.name} seed={res.seed}",
            f"# origin lat_deg={o.lat_deg!r} lon_deg={o.lon_deg!r} alt_m={o.alt_m!r}",
            "# frames: NED about the origin; body FRD; yaw 0..360 clockwise from north; "
            "t = raw log receive-time base (s)",
            ",".join(TRUTH_COLUMNS)]
    cols = dict(res.truth.columns())
    cols["yaw_deg"] = np.round(cols["yaw_deg"], 4) % 360.0  # never print "360.0000"
    table = np.column_stack([cols[c] for c in TRUTH_COLUMNS]).tolist()
    body = "\n".join(_FMT % tuple(row) for row in table)
    return "\n".join(head) + "\n" + body + ("\n" if body else "")


def stream_records(res: SimResult) -> list[tuple[int, int, int, bytes, bool]]:
    """All raw-log DATA records ``(t_ns, stream, seq, payload, tx)`` in file order."""
    sc, dev = res.scenario, res.devices
    rng = streams(res.seed)
    per_stream: list[tuple[Frames, str]] = [
        (imu_frames(dev.imu), "imu"), (dvl_frames(dev.dvl), "dvl"),
        (usbl_frames(sc, dev.usbl, dev.usbl_wire, dev.depth), "usbl")]
    links = {"imu": sc.imu.link, "dvl": sc.dvl.link, "usbl": sc.usbl.link}
    recs: list[tuple[int, int, int, bytes, bool]] = []
    for sid, (fr, name) in enumerate(per_stream):
        chunks = chunk_stream(rng(f"{name}.chunking"), fr.frames, fr.t_rx, links[name])
        recs.extend((t_ns, sid, i, data, False) for i, (t_ns, data) in enumerate(chunks))
        recs.extend((round(t * 1e9), sid, -1 - i, data, True) for i, (t, data) in
                    enumerate(fr.tx))
    recs.sort(key=lambda r: (r[0], r[1], r[2] if r[2] >= 0 else -1_000_000_000 - r[2]))
    return recs


def raw_log_bytes(res: SimResult) -> tuple[bytes, dict[str, int]]:
    """The whole ``raw.navdlog`` file and the DATA record count per stream."""
    buf = io.BytesIO()
    infos = [rawlog.StreamInfo(i, name, proto, transport) for i, name, proto, transport in STREAMS]
    meta = {"source": "navd simulate", "scenario": res.scenario.name, "seed": res.seed,
            "usbl_mode": res.scenario.usbl.mode}
    writer = rawlog.RawLogWriter(buf, infos, meta)
    counts = {name: 0 for _, name, _, _ in STREAMS}
    for t_ns, sid, _, data, tx in stream_records(res):
        writer.data(sid, t_ns, data, tx=tx)
        counts[STREAMS[sid][1]] += 1
    return buf.getvalue(), counts


def write_run(res: SimResult, out_dir: str | Path) -> RunFiles:
    """Write the three files of a run into ``out_dir`` (created if needed)."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    truth, scen, raw = out / "truth.csv", out / "scenario.yaml", out / "raw.navdlog"
    truth.write_text(truth_csv_text(res), encoding="utf-8")
    scen.write_text(f"# resolved scenario, seed {res.seed}\n" + dump_yaml(res.scenario),
                    encoding="utf-8")
    data, counts = raw_log_bytes(res)
    raw.write_bytes(data)
    return RunFiles(truth, scen, raw, counts)
