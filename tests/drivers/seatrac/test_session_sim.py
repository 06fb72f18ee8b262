"""Host session <-> simulated beacon, paired in memory with a manual clock."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import pytest

import drivers.seatrac as s
from drivers.seatrac.navfix import NavFix, decode_navfix, encode_navfix
from drivers.seatrac.session import HostSession, SessionConfig, State
from drivers.seatrac.sim import Remote, SimBeacon
from tests.drivers.harness import chunked

Link = Callable[[bytes], list[bytes]]


@dataclass
class Pair:
    """Session and sim joined by two decoders; ``link`` may chunk the host->sim bytes."""

    session: HostSession
    sim: SimBeacon
    link: Link = field(default=lambda b: [b])
    host_dec: s.Decoder = field(default_factory=s.Decoder)
    seen: list[s.Message] = field(default_factory=list)
    drop_to_sim: Callable[[bytes], bool] = field(default=lambda b: False)

    def _to_sim(self, frames: list[bytes], now: float) -> None:
        for f in frames:
            if self.drop_to_sim(f):
                continue
            for piece in self.link(f):
                self._to_host(self.sim.feed(piece, now), now)

    def _to_host(self, data: bytes, now: float) -> None:
        if not data:
            return
        self.host_dec.receive_data(data)
        while (ev := self.host_dec.next_event()) is not None:
            assert isinstance(ev, s.Message), ev
            self.seen.append(ev)
            self._to_sim(self.session.handle(ev, now), now)

    def run(self, until: float) -> None:
        """Advance time event by event up to ``until``."""
        now = 0.0
        while True:
            nxt = max(now, min(self.session.next_deadline(), self.sim.next_deadline()))
            if nxt > until:
                return
            now = nxt
            self._to_host(self.sim.poll(now), now)
            self._to_sim(self.session.poll(now), now)

    def count(self, cls: type) -> int:
        """How many ``cls`` messages the host received."""
        return sum(isinstance(m, cls) for m in self.seen)


def in_flight(sess: HostSession) -> int:
    """1 if a request is outstanding at the end of a run."""
    return int(sess.state in (State.ACK, State.RETRY, State.RESPONSE))


def make(part: s.PartNumber = s.PartNumber.X150, **cfg: object) -> Pair:
    """A pair with remote beacon 2 at 300 m east, 400 m north, 50 m deep."""
    sim = SimBeacon(part)
    sim.remotes[2] = Remote(2, 300.0, 400.0, 50.0)
    return Pair(HostSession(SessionConfig(beacon_id=2, **cfg)), sim)  # type: ignore[arg-type]


def test_x150_setup_and_ping_cycle() -> None:
    """SYS_INFO -> STATUS_CFG_SET -> one PING per period, each answered with a fix."""
    p = make()
    p.run(10.0)
    sess = p.session
    assert sess.is_x150
    assert sess.sys_info is not None
    assert sess.sys_info.hardware.part_number is s.PartNumber.X150
    assert sess.stats.fixes + in_flight(sess) == sess.stats.requests >= 9
    assert (sess.stats.timeouts, sess.stats.errors, sess.stats.busy) == (0, 0, 0)
    fix = sess.pop_fixes()[-1].fix
    assert fix.src_id == 2
    assert fix.range is not None
    assert fix.range.range_dist_m == pytest.approx(math.hypot(300, 400, 49.5), abs=0.05)
    assert fix.usbl is not None
    assert fix.usbl.azimuth_deg == pytest.approx(36.9, abs=0.05)
    assert fix.position == s.AcoPosition(300.0, 400.0, 50.0)
    assert p.count(s.Status) >= 8  # 1 Hz status output was configured
    assert sess.pop_fixes() == []


def test_x110_has_range_only() -> None:
    """An X110 reports part 843 and no USBL/position blocks (notes §5)."""
    p = make(s.PartNumber.X110)
    p.run(3.0)
    assert not p.session.is_x150
    fixes = p.session.pop_fixes()
    assert fixes
    assert all(f.fix.usbl is None and f.fix.position is None for f in fixes)


def test_one_request_in_flight() -> None:
    """Each PING_SEND is followed by its outcome before the next is sent."""
    p = make(period_s=0.1)  # shorter than the 0.66 s round trip
    p.run(10.0)
    sent = [m for m in p.sim.received if isinstance(m, s.PingSendCmd)]
    st = p.session.stats
    assert len(sent) == st.requests == st.fixes + st.errors + st.timeouts + in_flight(p.session)
    assert st.busy == 0  # the sim never saw an overlapping send


def test_busy_retried_once() -> None:
    """One CST_XCVR_BUSY: the same request is resent once and succeeds."""
    p = make()
    p.sim.inject_busy(1)
    p.run(1.9)
    st = p.session.stats
    assert (st.busy, st.requests, st.fixes) == (1, 2, 2)
    assert sum(isinstance(m, s.PingSendCmd) for m in p.sim.received) == 3


def test_busy_twice_gives_up_that_cycle() -> None:
    """Busy again on the retry: that cycle is abandoned, the next one works."""
    p = make()
    p.sim.inject_busy(2)
    p.run(1.9)
    st = p.session.stats
    assert (st.busy, st.requests, st.fixes) == (2, 2, 1)


def test_silent_remote_gives_ping_error() -> None:
    """A remote that does not answer: the beacon's PING_ERROR ends each request."""
    p = make(response_timeout_s=5.0)
    p.sim.remotes[2] = Remote(2, 300.0, 400.0, 50.0, responds=False)
    p.run(6.0)
    assert p.count(s.PingError) >= 2
    assert p.session.stats.errors == p.count(s.PingError)
    assert p.session.stats.fixes == 0


def test_session_timeout_when_beacon_goes_quiet() -> None:
    """No ack at all: the session's own deadline fires and it carries on."""
    p = make()
    p.drop_to_sim = lambda f: f.startswith(b"#40")
    p.run(5.0)
    st = p.session.stats
    assert st.timeouts + in_flight(p.session) == st.requests >= 4
    assert p.session.state in (State.IDLE, State.ACK)


def test_foreign_response_ignored_and_counted() -> None:
    """A PING_RESP from beacon 3 while waiting for beacon 2 is counted, not taken."""
    p = make()
    p.run(0.2)  # setup done, first ping acknowledged, response pending
    assert p.session.state is State.RESPONSE
    other = SimBeacon()
    foreign = s.PingResp(other._fix(Remote(3, 1.0, 1.0, 1.0), s.AmsgType.MSG_REQU))
    assert p.session.handle(foreign, 0.3) == []
    assert p.session.stats.foreign == 1
    assert p.session.state is State.RESPONSE
    p.run(1.0)
    assert p.session.stats.fixes == 1


def test_nav_query_mode() -> None:
    """NAV_QUERY_SEND mode: remote depth comes back in the NAV_QUERY_RESP."""
    p = make(mode="nav", query_flags=s.NavQueryFlags.QRY_DEPTH | s.NavQueryFlags.QRY_ATTITUDE)
    p.run(3.0)
    fixes = p.session.pop_fixes()
    assert fixes
    nq = fixes[0]
    assert isinstance(nq, s.NavQueryResp)
    assert nq.remote_depth_m == 50.0
    assert nq.remote_attitude == s.Attitude(0.0, 0.0, 0.0)
    assert nq.fix.position_enhanced


def test_setup_resend_backs_off() -> None:
    """Lost SYS_INFO requests are resent with a growing, capped interval."""
    p = make()
    lost = [0]

    def drop(frame: bytes) -> bool:
        if frame.startswith(b"#02") and lost[0] < 3:
            lost[0] += 1
            return True
        return False

    p.drop_to_sim = drop
    p.run(20.0)
    assert p.session.stats.setup_retries == 3
    assert p.session.is_x150
    assert p.session.stats.fixes > 0


@pytest.mark.parametrize("size", [1, 3, 7])
def test_chunked_link_same_outcome(size: int) -> None:
    """Byte-wise and chunked host->sim delivery give the same conversation."""
    ref = make()
    ref.run(5.0)
    p = make()
    p.link = lambda b: chunked(b, size)
    p.run(5.0)
    assert p.seen == ref.seen


def test_mode_b_navfix_via_dat_receive() -> None:
    """The vehicle's beacon delivers a surface station's navfix in a DAT_RECEIVE."""
    veh = SimBeacon(s.PartNumber.X110, beacon_id=1)
    nf = NavFix(3, 15, 1, 250, lat_deg=43.5, lon_deg=-1.25, depth_m=20.0, sigma_h_m=2.0)
    veh.deliver_dat(15, encode_navfix(nf), 1.0)
    assert veh.poll(0.5) == b""
    dec = s.Decoder()
    dec.receive_data(veh.poll(1.0))
    msg = dec.next_event()
    assert isinstance(msg, s.DatReceive)
    assert msg.fix.src_id == 15
    assert decode_navfix(msg.packet_data) == nf


def test_sim_commands() -> None:
    """The sim answers the configuration commands like the beacon."""
    sim = SimBeacon(s.PartNumber.X110, beacon_id=4)

    def ask(cmd: s.Message) -> s.Message:
        dec = s.Decoder()
        dec.receive_data(sim.feed(s.encode(cmd), 2.0))
        ev = dec.next_event()
        assert isinstance(ev, s.Message)
        return ev

    info = ask(s.SysInfoCmd())
    assert isinstance(info, s.SysInfo)
    assert info.hardware.part_number is s.PartNumber.X110
    got = ask(s.SettingsGetCmd())
    assert isinstance(got, s.SettingsGetResp)
    assert got.settings.xcvr_beacon_id == 4
    assert ask(s.SettingsSetCmd(got.settings)) == s.SettingsSetResp(s.Cst.OK)
    assert ask(s.SettingsSaveCmd()) == s.SettingsSaveResp(s.Cst.OK)
    assert ask(s.SysAliveCmd()) == s.SysAlive(2)
    st = ask(s.StatusCmd(0x3F))
    assert isinstance(st, s.Status)
    assert st.ahrs_comp is not None
    bad = ask(s.PingSendCmd(2, s.AmsgType.MSG_OWAY))
    assert bad == s.PingSendResp(s.Cst.CMD_PARAM_INVALID, s.Bid.BEACON_ID_2)
    assert ask(s.StatusCfgSetCmd(0x01, s.StatusMode.HZ10)) == s.StatusCfgSetResp(s.Cst.OK)
    assert ask(s.StatusCfgGetCmd()) == s.StatusCfg(0x01, s.StatusMode.HZ10)
    assert sim.poll(3.05).count(b"$10") == 10  # 10 Hz for one second
