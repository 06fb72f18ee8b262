"""Host links: when each message's last byte reaches the host, and how reads chunk bytes.

Two stages, so the measurement level never needs the bytes:

1. :func:`arrival_times` (measurement level) gives each message's receive time
   ``t_rx``: send time + fixed latency + exponential jitter, made non-decreasing
   (a byte stream is ordered), and with probability ``burst_prob`` a message is
   held and delivered with the next one (a USB-serial latency-timer burst), so
   both share the later ``t_rx``.
2. :func:`chunk_stream` (byte level) cuts the concatenated encoded messages into
   read records. A read that completes message *k* is stamped ``t_rx[k]``; every
   boundary between messages with different ``t_rx`` is a record boundary or,
   with probability ``split_across_prob``, falls a little way into the next
   message (the read caught its first bytes); with probability ``split_prob`` a
   message arrives in two reads, the first stamped earlier by the serial time of
   the bytes still to come. So a decoder stamping each message with the record
   that completes it recovers exactly ``t_rx`` from the raw log.
"""

from __future__ import annotations

import numpy as np

from navd.sim.noise import F64
from navd.sim.params import Link


def arrival_times(rng: np.random.Generator, t_send: F64, link: Link) -> F64:
    """Host receive times of messages sent at ``t_send`` (sorted) over ``link``."""
    n = len(t_send)
    if n == 0:
        return np.empty(0)
    jitter = rng.exponential(link.latency_jitter_s, n) if link.latency_jitter_s > 0 else 0.0
    t_rx = np.maximum.accumulate(t_send + link.latency_s + jitter)
    held = rng.random(n) < link.burst_prob
    held[-1] = False
    if held.any():
        # A held message takes the receive time of the next message that is not held.
        idx = np.arange(n)
        nxt = np.where(~held, idx, n)
        nxt = np.minimum.accumulate(nxt[::-1])[::-1]
        t_rx = t_rx[np.minimum(nxt, n - 1)]
    return np.round(t_rx * 1e9) * 1e-9  # on the raw log's integer-nanosecond grid


def chunk_stream(rng: np.random.Generator, frames: list[bytes], t_rx: F64,
                 link: Link) -> list[tuple[int, bytes]]:
    """Cut encoded ``frames`` (received at ``t_rx``) into ``(t_ns, bytes)`` read records."""
    if not frames:
        return []
    data = b"".join(frames)
    ends = np.cumsum([len(f) for f in frames])
    starts = ends - np.array([len(f) for f in frames])
    t_ns = np.round(np.asarray(t_rx) * 1e9).astype(np.int64)
    n = len(frames)
    byte_ns = 10e9 / link.baud
    u = rng.random((n, 4))
    cuts: list[tuple[int, int]] = []  # (end offset of a record, its stamp), increasing
    last_cut, prev_stamp = 0, int(t_ns[0])
    for k in range(n):
        s, e = int(starts[k]), int(ends[k])
        lo = max(s + 1, last_cut + 1)
        if u[k, 0] < link.split_prob and e - lo >= 1:  # frame k arrives in two reads
            cut = lo + int(u[k, 1] * (e - lo))
            if k > 0 and ends[k - 1] > last_cut:  # the read also completes frame k-1
                stamp = int(t_ns[k - 1])
            else:
                stamp = max(prev_stamp, int(t_ns[k] - (e - cut) * byte_ns))
            cuts.append((cut, stamp))
            last_cut, prev_stamp = cut, stamp
        if k == n - 1 or t_ns[k + 1] != t_ns[k]:
            end = e
            if k < n - 1 and u[k, 2] < link.split_across_prob and len(frames[k + 1]) > 2:
                end += 1 + int(u[k, 3] * (len(frames[k + 1]) - 2))  # caught k+1's first bytes
            cuts.append((end, int(t_ns[k])))
            last_cut, prev_stamp = end, int(t_ns[k])
    out: list[tuple[int, bytes]] = []
    pos = 0
    for end, stamp in cuts:
        if end > pos:
            out.append((stamp, data[pos:end]))
            pos = end
    return out
