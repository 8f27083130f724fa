"""Which datagrams are worth parsing: a look at the MAVLink headers before pymavlink's parser.

pymavlink's parser costs ≈ 80 µs per frame (pure Python: header, CRC, payload unpack, a message
object), so a vessel flooded with fuzzed frames spent most of its time parsing frames nothing on
board reads. ``FrameScreen.admit(datagram)`` walks a datagram's frames by their headers alone
(a few µs) and passes it to the parser only when it is a sequence of whole MAVLink 1 / 2 frames
of which at least one is wanted (``ScreenRule.wants(msgid, sysid)``: a message some part of this
vessel acts on, from a sender it acts on it from). Dropped, by reason:

  malformed   not whole frames: noise, a truncated frame, trailing bytes, a MAVLink 2
              incompatibility flag other than "signed" (the spec: such a frame must be dropped)
              -> ``rejected_input`` (as pymavlink's BAD_DATA was) and ``screened_malformed``
  unwanted    whole frames, but none wanted: a message id no part of the vessel reads, the
              vessel's own sysid echoed back, leader telemetry from a vessel that is not the
              leader -> ``ignored_frames`` (not an error: a GCS sends what it likes)

What passes is checked in full by the parser (CRC, signature, replay), as before. One datagram
carries whole frames (MAVLink over UDP); a stream transport (TCP) is not screened. On Linux the
same rule also runs in the kernel, as a socket filter (socket_filter.py), so most of a flood never
reaches Python at all; this screen is the rest of it (datagrams of several frames) and the
fallback elsewhere.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass

MAGIC_V1, MAGIC_V2 = 0xFE, 0xFD
HEADER_V1, HEADER_V2 = 6, 10  # bytes before the payload
CRC_LEN, SIGNATURE_LEN = 2, 13
IFLAG_SIGNED = 0x01  # the only MAVLink 2 incompatibility flag defined


def frames_of(data: bytes) -> list[tuple[int, int]] | None:
    """(msgid, sysid) of each frame of a datagram, or None if it is not whole MAVLink frames."""
    out, i, n = [], 0, len(data)
    while i < n:
        magic = data[i]
        if magic == MAGIC_V2:
            if i + HEADER_V2 + CRC_LEN > n or data[i + 2] & ~IFLAG_SIGNED:
                return None
            size = HEADER_V2 + data[i + 1] + CRC_LEN + (SIGNATURE_LEN if data[i + 2] & IFLAG_SIGNED else 0)
            msgid, sysid = data[i + 7] | data[i + 8] << 8 | data[i + 9] << 16, data[i + 5]
        elif magic == MAGIC_V1:
            if i + HEADER_V1 + CRC_LEN > n:
                return None
            size, msgid, sysid = HEADER_V1 + data[i + 1] + CRC_LEN, data[i + 5], data[i + 3]
        else:
            return None
        if i + size > n:
            return None
        out.append((msgid, sysid))
        i += size
    return out or None


@dataclass(frozen=True)
class ScreenRule:
    """What a vessel reads over MAVLink, and from whom."""
    own_sysid: int
    from_anyone: frozenset[int]  # message ids read from any sender but the vessel itself
    from_leader: frozenset[int] = frozenset()  # message ids read only from the leader
    leader_sysid: int | None = None  # None: the vessel follows no one

    def wants(self, msgid: int, sysid: int) -> bool:
        if sysid == self.own_sysid:
            return False
        return msgid in self.from_anyone or (sysid == self.leader_sysid and msgid in self.from_leader)


class FrameScreen:
    def __init__(self, rule: ScreenRule, counters: Counter) -> None:
        self.rule = rule  # replaced whole when the leader changes (FOLL_SYSID)
        self.counters = counters

    def admit(self, data: bytes) -> bool:
        frames = frames_of(data)
        if frames is None:
            self.counters["rejected_input"] += 1
            self.counters["screened_malformed"] += 1
            return False
        wants = self.rule.wants
        for msgid, sysid in frames:
            if wants(msgid, sysid):
                return True
        self.counters["ignored_frames"] += 1
        return False
