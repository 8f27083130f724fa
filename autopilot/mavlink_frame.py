"""Unsigned MAVLink 2 frames, packed without pymavlink's generic ``_pack``.

Every lockstep tick sends SYSTEM_TIME and the due streams, and pymavlink's ``MAVLink_message._pack``
(a header object, two CRC objects, a byte-by-byte trailing-zero trim) was the largest single
cost of the loop's telemetry (about 19 us of a 25 us send on the shared 2-core box). Here the
payload still comes from the message's own generated ``pack`` (every field type, arrays, char
fields, extensions exactly as pymavlink lays them out); only the framing is done here: the
trailing zeros trimmed (MAVLink 2, at least one byte kept), the header in one struct call, the
X.25 CRC with the message's CRC_EXTRA (pymavlink's own x25crc), the same side effects on the
message (``_header``, ``_payload``, ``_crc``, ``_msgbuf``). Signed or MAVLink 1 frames are left
to pymavlink. tests/test_mavlink_frame.py compares the bytes with pymavlink's for every message
the vehicle sends.
"""

from __future__ import annotations

import struct

from pymavlink.dialects.v20 import common as mav

_HEADER = struct.Struct("<BBBBBBBHB")  # STX, len, incompat, compat, seq, sysid, compid, msgid (24 bit)
_CRC = struct.Struct("<H")
MAVLINK2 = float(mav.WIRE_PROTOCOL_VERSION) == 2.0


def _payload_only(mav_obj, crc_extra: int, payload: bytes, force_mavlink1: bool = False):
    return crc_extra, payload


def payload_of(msg, link) -> tuple[int, bytes]:
    """(CRC_EXTRA, payload) as the message's generated pack lays them out, untrimmed."""
    msg._pack = _payload_only  # the generated pack ends in self._pack(mav, crc_extra, payload)
    try:
        return type(msg).pack(msg, link)
    finally:
        del msg._pack


def pack(msg, link) -> bytes:
    """The frame pymavlink's ``msg.pack(link)`` would give, for the link's current sequence number."""
    if not MAVLINK2 or link.signing.sign_outgoing:
        return msg.pack(link)
    crc_extra, payload = payload_of(msg, link)
    payload = payload.rstrip(b"\0") or payload[:1]
    h = msg._header
    h.mlen, h.seq, h.srcSystem, h.srcComponent = len(payload), link.seq, link.srcSystem, link.srcComponent
    h.incompat_flags = h.compat_flags = 0
    head = _HEADER.pack(mav.PROTOCOL_MARKER_V2, len(payload), 0, 0, link.seq, link.srcSystem, link.srcComponent,
                        h.msgId & 0xFFFF, h.msgId >> 16)
    crc = mav.x25crc(head[1:] + payload)
    crc.accumulate(bytes((crc_extra,)))
    frame = head + payload + _CRC.pack(crc.crc)
    msg._payload, msg._crc, msg._msgbuf = payload, crc.crc, bytearray(frame)
    return frame
