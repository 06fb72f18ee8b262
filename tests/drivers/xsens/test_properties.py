"""Hypothesis: random, truncated and bit-flipped streams never raise, resync, stay bounded."""

from __future__ import annotations

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from drivers._core import FrameError
from drivers.xsens import (
    Decoder,
    Error,
    GoToConfigAck,
    Message,
    MTData2,
    Precision,
    SetOutputConfiguration,
    Unknown,
    encode,
)
from drivers.xsens.mids import MAX_EXT_LEN
from tests.drivers.harness import chunked, decode_all, messages

SETTINGS = settings(max_examples=200, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
MAX_CLAIM = MAX_EXT_LEN + 7  # the most bytes a false preamble can claim
f32 = st.floats(-1e3, 1e3, allow_nan=False, width=32)
vec3 = st.tuples(f32, f32, f32)


@st.composite
def mtdata2(draw: st.DrawFn) -> MTData2:
    return MTData2.from_values(
        packet_counter=draw(st.integers(0, 0xFFFF)),
        sample_time_fine=draw(st.integers(0, 2**32 - 1)),
        quaternion=draw(st.none() | st.tuples(f32, f32, f32, f32)),
        acc=draw(vec3), gyr=draw(st.none() | vec3), mag=draw(st.none() | vec3),
        status_word=draw(st.integers(0, 2**32 - 1)),
        precision=draw(st.sampled_from([Precision.Float32, Precision.Float64])))


messages_st = st.one_of(
    mtdata2(),
    st.just(GoToConfigAck()),
    st.builds(Error, st.integers(0, 255)),
    st.builds(SetOutputConfiguration,
              st.lists(st.tuples(st.integers(0, 0xFFFF), st.integers(0, 0xFFFF)),
                       min_size=1, max_size=8)),
    st.builds(Unknown, st.sampled_from([0x62, 0xA0, 0x0D]), st.just(0xFF),
              st.binary(max_size=400)),
)


def clean_frame(msg: Message) -> bytes | None:
    """The frame, or None when it holds a 0xFA after its preamble (a possible false start)."""
    frame = encode(msg)
    return None if 0xFA in frame[1:] else frame


clean_frames = st.lists(messages_st.map(clean_frame).filter(lambda f: f is not None),
                        min_size=1, max_size=12)


def drain(dec: Decoder) -> list[object]:
    out = []
    while (ev := dec.next_event()) is not None:
        assert isinstance(ev, (Message, FrameError)), ev
        out.append(ev)
    return out


@SETTINGS
@given(st.binary(max_size=3000), st.integers(1, 300))
def test_random_bytes_never_raise_and_are_fully_accounted(data: bytes, size: int) -> None:
    dec = Decoder(max_buffer=4096)
    for chunk in chunked(data, size):
        dec.receive_data(chunk)
        drain(dec)
        assert len(dec._buf) <= 4096
    dec.receive_data(b"")
    drain(dec)
    assert dec.next_event() is None
    assert len(dec._buf) == 0  # nothing is left stuck at EOF
    assert dec.stats.bytes_in == len(data)


@SETTINGS
@given(st.binary(max_size=600), st.lists(st.integers(1, 50), min_size=1, max_size=20))
def test_random_bytes_split_invariant(data: bytes, cuts: list[int]) -> None:
    chunks, i = [], 0
    for c in cuts:
        chunks.append(data[i : i + c])
        i += c
    chunks.append(data[i:])
    assert messages(decode_all(Decoder, chunks)) == messages(decode_all(Decoder, [data]))


@SETTINGS
@given(st.lists(messages_st, min_size=1, max_size=10), st.binary(max_size=64), st.data())
def test_frames_after_garbage_are_recovered(msgs: list[Message], junk: bytes,
                                            data: st.DataObject) -> None:
    junk = junk.replace(b"\xfa", b"\x00")  # junk with no preamble in it
    stream = b"".join(encode(m) + junk[: data.draw(st.integers(0, len(junk)))] for m in msgs)
    got = messages(decode_all(Decoder, chunked(stream, data.draw(st.integers(1, 97)))))
    assert got == msgs


@SETTINGS
@given(clean_frames, st.integers(0, 10_000))
def test_truncated_stream_keeps_every_complete_frame(frames: list[bytes], cut: int) -> None:
    stream = b"".join(frames)
    cut %= len(stream) + 1
    complete, end = [], 0
    for f in frames:
        if end + len(f) <= cut:
            complete.append(f)
        end += len(f)
    events = decode_all(Decoder, [stream[:cut]])
    assert [encode(m) for m in messages(events)] == complete
    if cut < len(stream) and sum(map(len, complete)) < cut:
        assert any(isinstance(e, FrameError) and e.kind == "truncated" for e in events)


@SETTINGS
@given(clean_frames, clean_frames, st.lists(st.integers(0, 10**6), min_size=1, max_size=6),
       st.integers(1, 64))
def test_bit_flips_then_every_intact_frame_recovered(before: list[bytes], damaged: list[bytes],
                                                     flips: list[int], size: int) -> None:
    after = [encode(GoToConfigAck())] * (MAX_CLAIM // 5 + 5)
    mid = bytearray(b"".join(damaged))
    for f in flips:
        mid[(f >> 3) % len(mid)] ^= 1 << (f & 7)
    head = b"".join(before)
    stream = head + bytes(mid) + b"".join(after)
    got = [encode(m) for m in messages(decode_all(Decoder, chunked(stream, size)))]
    assert got[: len(before)] == before  # nothing before the damage is lost
    # frames starting beyond any false preamble's reach are all recovered
    safe_from = len(head) + len(mid) + MAX_CLAIM
    pos, safe = len(head) + len(mid), []
    for f in after:
        if pos >= safe_from:
            safe.append(f)
        pos += len(f)
    assert got[len(got) - len(safe):] == safe
