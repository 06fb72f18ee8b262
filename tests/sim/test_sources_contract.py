"""Contract with ``navd.sources``: decoding raw.navdlog gives SimResult.measurements.

Values and ``t_rx`` must match exactly; ``t`` (time of validity) within the host-side
latency sources cannot see (a few ms, see navd/sim/conventions.md).
"""

from __future__ import annotations

import pytest

from navd import rawlog
from navd.sim import load_scenario, simulate
from navd.sim.output import raw_log_bytes

sources = pytest.importorskip("navd.sources")


@pytest.mark.parametrize("mode", ["relay", "reverse"])
def test_sources_rebuild_the_measurements(mode: str) -> None:
    sc = load_scenario("lawnmower", {"duration_s": 150, "usbl.mode": mode})
    res = simulate(sc, seed=21)
    data, _ = raw_log_bytes(res)
    reader = rawlog.RawLogReader()
    records = list(reader.feed(data))
    src = sources.Sources(usbl_mode=mode,
                          station_ned=(sc.station.north_m, sc.station.east_m, sc.station.down_m))
    for info in reader.streams.values():
        src.add_stream(info.name, info.protocol)
    got = []
    for rec in records:
        if rec.kind is rawlog.RecordKind.DATA and not rec.tx:
            got += src.feed(reader.streams[rec.stream].name, rec.t, rec.payload)
    def key(m: object) -> tuple[str, float]:
        return type(m).__name__, m.t_rx  # type: ignore[attr-defined]
    mine = sorted(res.measurements, key=key)
    theirs = sorted(got, key=key)
    assert len(theirs) == len(mine)
    for a, b in zip(mine, theirs, strict=True):
        assert type(a) is type(b)
        assert a.t_rx == b.t_rx
        assert b.t == pytest.approx(a.t, abs=0.05)
        for name in a.__slots__:
            if name not in ("t", "t_rx"):
                assert getattr(b, name) == pytest.approx(getattr(a, name), abs=1e-9), name
