"""MAVLink FTP (FILE_TRANSFER_PROTOCOL): this vehicle has no file server, and says so at once.

Ground stations try FTP before the PARAM protocol: MAVProxy asks for ``@PARAM/param.pck`` on
every ``param fetch`` and only falls back to PARAM_REQUEST_LIST after its FTP request times out
(several seconds, longer on a loaded machine). Answering every request with a NAK carrying
``UnknownCommand`` — the FTP spec's reply for an opcode the server does not implement — makes
that fall-back immediate. AUTOPILOT_VERSION does not advertise MAV_PROTOCOL_CAPABILITY_FTP.

Payload layout (MAVLink FTP spec, "Payload"): seq u16, session u8, opcode u8, size u8,
req_opcode u8, burst_complete u8, padding u8, offset u32, data[239].
"""

from __future__ import annotations

import struct

HEADER = struct.Struct("<HBBBBBBI")
PAYLOAD_LEN = 251
OP_NAK = 129
ERR_UNKNOWN_COMMAND = 7


def nak_payload(request: bytes | list[int]) -> list[int] | None:
    """The NAK answering one FTP request payload, or None when it is too short to be one."""
    raw = bytes(request)
    if len(raw) < HEADER.size:
        return None
    seq, session, opcode, _size, _req, _burst, _pad, _offset = HEADER.unpack_from(raw)
    if opcode == OP_NAK or opcode == 128:  # a reply (ACK/NAK), not a request: never answer it
        return None
    reply = HEADER.pack((seq + 1) & 0xFFFF, session, OP_NAK, 1, opcode, 0, 0, 0) + bytes([ERR_UNKNOWN_COMMAND])
    return list(reply.ljust(PAYLOAD_LEN, b"\0"))


def refuse_ftp(enc, send, counters, msg) -> None:
    """Answer one FILE_TRANSFER_PROTOCOL message: a NAK (counted ftp_nak), or nothing for a reply
    or a runt (counted rejected_ftp)."""
    reply = nak_payload(msg.payload)
    if reply is None:
        counters["rejected_ftp"] += 1
        return
    counters["ftp_nak"] += 1
    send(enc.file_transfer_protocol_encode(0, msg.get_srcSystem(), msg.get_srcComponent(), reply))
