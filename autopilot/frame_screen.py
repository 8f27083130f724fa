"""Which datagrams are worth parsing: a look at the MAVLink headers before pymavlink's parser.

pymavlink's parser costs ≈ 80 µs per frame (pure Python: header, CRC, payload unpack, a message
object), so a vessel flooded with fuzzed frames spent most of its time parsing frames nothing on
board reads. ``FrameScreen.admit(datagram)`` walks a datagram's frames by their headers alone
(a few µs) and, when it is a sequence of whole MAVLink 1 / 2 frames, passes the parser only the
wanted ones (``ScreenRule.wants(msgid, sysid, signed)``: a message some part of this vessel acts
on, from a sender it acts on it from, signed if it must be) with a good CRC. Dropped, by reason:

  malformed   not whole frames: noise, a truncated frame, trailing bytes, a MAVLink 2
              incompatibility flag other than "signed" (the spec: such a frame must be dropped)
              -> ``rejected_input`` (as pymavlink's BAD_DATA was) and ``screened_malformed``
  unwanted    a message id no part of the vessel reads, the vessel's own sysid echoed back,
              leader telemetry from a vessel that is not the leader -> ``ignored_frames``, one
              per frame (not an error: a GCS sends what it likes)
  bad CRC     a wanted frame whose CRC fails (a bit flipped on the way, or forged) ->
              ``rejected_input`` and ``screened_bad_crc`` (≈ 2 µs here, ≈ 50 µs in the parser)
  unsigned    signing on, a frame without a signature of an id read only signed (commands,
              parameter sets, leader telemetry: ``ScreenRule.signed_only``) -> ``unsigned_refused``,
              as the parser counts them

What passes is checked in full by the parser (CRC again, signature, replay), as before. One datagram
carries whole frames (MAVLink over UDP); a stream transport (TCP) is not screened. On Linux the
same rule also runs in the kernel, as a socket filter (socket_filter.py), so most of a flood never
reaches Python at all; this screen does the rest (datagrams of several frames, signatures
required, CRCs) and all of it elsewhere.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass

from pymavlink.dialects.v20.common import mavlink_map
from pymavlink.generator.mavcrc import x25crc

MAGIC_V1, MAGIC_V2 = 0xFE, 0xFD
HEADER_V1, HEADER_V2 = 6, 10  # bytes before the payload
CRC_LEN, SIGNATURE_LEN = 2, 13
IFLAG_SIGNED = 0x01  # the only MAVLink 2 incompatibility flag defined


def _walk(data: bytes) -> list[tuple[int, int, bool, int, int]] | None:
    """(msgid, sysid, signed, start, crc_at) of each frame, or None if not whole frames; the
    frame's CRC covers data[start + 1:crc_at] and its CRC_EXTRA, and sits at data[crc_at:crc_at + 2]."""
    out, i, n = [], 0, len(data)
    while i < n:
        magic = data[i]
        if magic == MAGIC_V2:
            if i + HEADER_V2 + CRC_LEN > n or data[i + 2] & ~IFLAG_SIGNED:
                return None
            signed = bool(data[i + 2] & IFLAG_SIGNED)
            crc_at = i + HEADER_V2 + data[i + 1]
            size = HEADER_V2 + data[i + 1] + CRC_LEN + (SIGNATURE_LEN if signed else 0)
            msgid, sysid = data[i + 7] | data[i + 8] << 8 | data[i + 9] << 16, data[i + 5]
        elif magic == MAGIC_V1:
            if i + HEADER_V1 + CRC_LEN > n:
                return None
            crc_at, signed = i + HEADER_V1 + data[i + 1], False
            size, msgid, sysid = HEADER_V1 + data[i + 1] + CRC_LEN, data[i + 5], data[i + 3]
        else:
            return None
        if i + size > n:
            return None
        out.append((msgid, sysid, signed, i, crc_at))
        i += size
    return out or None


def frames_of(data: bytes) -> list[tuple[int, int, bool]] | None:
    """(msgid, sysid, signed) of each frame of a datagram, or None if it is not whole MAVLink frames."""
    walked = _walk(data)
    return None if walked is None else [(m, s, g) for m, s, g, _, _ in walked]


def crc_ok(data: bytes, msgid: int, start: int, crc_at: int) -> bool:
    """The frame's X.25 CRC (with its message's CRC_EXTRA) as the parser checks it; an id this
    dialect does not know has no CRC_EXTRA: False."""
    cls = mavlink_map.get(msgid)
    if cls is None:
        return False
    crc = x25crc(data[start + 1:crc_at] + bytes((cls.crc_extra,))).crc
    return crc == data[crc_at] | data[crc_at + 1] << 8


@dataclass(frozen=True)
class ScreenRule:
    """What a vessel reads over MAVLink, and from whom."""
    own_sysid: int
    from_anyone: frozenset[int]  # message ids read from any sender but the vessel itself
    from_leader: frozenset[int] = frozenset()  # message ids read only from the leader
    leader_sysid: int | None = None  # None: the vessel follows no one
    signed_only: frozenset[int] = frozenset()  # ids read only signed (signing on: the link's UNSIGNED_REFUSED)

    def reads(self, msgid: int, sysid: int) -> bool:
        """Whether the vessel reads this message from this sender at all (signed or not)."""
        if sysid == self.own_sysid:
            return False
        return msgid in self.from_anyone or (sysid == self.leader_sysid and msgid in self.from_leader)

    def wants(self, msgid: int, sysid: int, signed: bool) -> bool:
        return self.reads(msgid, sysid) and (signed or msgid not in self.signed_only)


class FrameScreen:
    def __init__(self, rule: ScreenRule, counters: Counter) -> None:
        self.rule = rule  # replaced whole when the leader changes (FOLL_SYSID)
        self.counters = counters

    def admit(self, data: bytes) -> bytes | None:
        """The datagram's wanted frames with a good CRC, in order (``data`` itself when that is
        every frame), or None: nothing to parse. A sender that bundles a tick's frames in one
        datagram (mavlink_link.py ``hold``) then costs the parser only the frames this vessel
        reads; each frame left out is counted once, by its reason."""
        frames = _walk(data)
        if frames is None:
            self.counters["rejected_input"] += 1
            self.counters["screened_malformed"] += 1
            return None
        rule, kept = self.rule, []
        for msgid, sysid, signed, start, crc_at in frames:
            if rule.wants(msgid, sysid, signed):
                if crc_ok(data, msgid, start, crc_at):
                    kept.append((start, crc_at + CRC_LEN + (SIGNATURE_LEN if signed else 0)))
                else:
                    self.counters["rejected_input"] += 1  # as the parser's BAD_DATA
                    self.counters["screened_bad_crc"] += 1
            elif rule.reads(msgid, sysid):
                self.counters["unsigned_refused"] += 1  # read only signed (the parser would refuse it too)
            else:
                self.counters["ignored_frames"] += 1
        if len(kept) == len(frames):
            return data
        return b"".join(data[a:b] for a, b in kept) or None
