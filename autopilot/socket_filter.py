"""The frame screen's rule in the kernel: a Linux socket filter (classic BPF, SO_ATTACH_FILTER)
on each MAVLink UDP socket, so a datagram the vessel would drop unparsed is dropped before it is
queued: no wake-up, no recvfrom, no Python (a flood then costs the vessel ≈ nothing; in Python
the cheapest drop is ≈ 10 µs of CPU per datagram, see tests/benchmarks/bench_ingress.py).

The program decides single-frame datagrams, the MAVLink-over-UDP norm, exactly as
``ScreenRule.reads`` and ``frames_of`` do (frame_screen.py):

  drop   a first byte that is no MAVLink magic; a MAVLink 2 incompatibility flag other than
         "signed"; a datagram shorter than its frame's header says (truncated); a frame from the
         vessel's own sysid; a message id the rule does not read (from this sender)
  keep   a wanted frame (an id read only signed, ``ScreenRule.signed_only``, is kept signed or
         not: the Python screen refuses the unsigned ones and counts them in unsigned_refused,
         which the kernel could not, for ~10 µs each against the parser's ~80); and, for the
         Python screen to decide, a datagram longer than its first
         frame (several frames, or trailing bytes), and a message id above 255 if the rule reads
         any (the program compares ids up to 255 only; every id read today is below 256)

The kernel counts what a filter drops in the socket's drop count (``sk_drops``, with queue
overflows), read back with SO_MEMINFO: ``kernel_drops(sock)``. Elsewhere than Linux ``attach``
returns False and the Python screen does all of it.

A UDP socket's filter sees the datagram from its UDP header: the MAVLink frame starts at byte 8.
"""

from __future__ import annotations

import ctypes
import socket
import struct
import sys

from autopilot.frame_screen import (CRC_LEN, HEADER_V1, HEADER_V2, IFLAG_SIGNED, MAGIC_V1, MAGIC_V2, SIGNATURE_LEN,
                                    ScreenRule)

SO_ATTACH_FILTER, SO_DETACH_FILTER = 26, 27  # linux/asm-generic/socket.h
SO_MEMINFO = 55
SK_MEMINFO_DROPS = 8  # index of sk_drops in SO_MEMINFO's u32 array
UDP_HEADER = 8
KEEP_ALL = 0xFFFFFFFF

# classic BPF opcodes (linux/filter.h)
LDB_ABS, LDH_ABS, LD_LEN, LD_MEM, ST_MEM = 0x30, 0x28, 0x80, 0x60, 0x02
ADD_K, TAX, RET_K = 0x04, 0x07, 0x06
JA, JEQ_K, JEQ_X, JGT_X, JSET_K = 0x05, 0x15, 0x1D, 0x2D, 0x45


def _assemble(code: list[tuple]) -> list[tuple[int, int, int, int]]:
    """(op, k) / (op, k, jt, jf) / ("label", name) / (JA, name) -> sock_filter tuples, jumps resolved."""
    labels, flat = {}, []
    for ins in code:
        if ins[0] == "label":
            labels[ins[1]] = len(flat)
        else:
            flat.append(ins)

    def rel(i: int, target) -> int:
        if isinstance(target, int):
            return target
        off = labels[target] - (i + 1)
        if not 0 <= off <= 255:
            raise ValueError(f"BPF jump to {target} out of range ({off})")
        return off

    out = []
    for i, ins in enumerate(flat):
        op, k = ins[0], ins[1]
        if op == JA:
            out.append((JA, 0, 0, labels[k] - (i + 1)))
        elif len(ins) == 4:
            out.append((op, rel(i, ins[2]), rel(i, ins[3]), k))
        else:
            out.append((op, 0, 0, k))
    return out


def program(rule: ScreenRule) -> list[tuple[int, int, int, int]]:
    """The rule as a classic BPF program (see the module docstring for what it decides)."""
    p = UDP_HEADER
    high = any(i > 255 for i in rule.from_anyone | rule.from_leader)  # then the Python screen decides those
    code: list[tuple] = [
        (LDB_ABS, p), (JEQ_K, MAGIC_V2, "v2", 0), (JEQ_K, MAGIC_V1, "v1", "drop"),
        ("label", "v2"),
        (LDB_ABS, p + 2), (JSET_K, 0xFF & ~IFLAG_SIGNED, "drop", 0), (JSET_K, IFLAG_SIGNED, "v2signed", 0),
        (LDB_ABS, p + 1), (ADD_K, p + HEADER_V2 + CRC_LEN), (JA, "v2size"),
        ("label", "v2signed"),
        (LDB_ABS, p + 1), (ADD_K, p + HEADER_V2 + CRC_LEN + SIGNATURE_LEN),
        ("label", "v2size"),
        (TAX, 0), (LD_LEN, 0), (JGT_X, 0, "keep", 0), (JEQ_X, 0, 0, "drop"),
        (LDB_ABS, p + 5), (JEQ_K, rule.own_sysid, "drop", 0), (ST_MEM, 0),
        (LDH_ABS, p + 8), (JEQ_K, 0, 0, "keep" if high else "drop"),  # an id above 255
        (LDB_ABS, p + 7), (JA, "ids"),
        ("label", "v1"),
        (LDB_ABS, p + 1), (ADD_K, p + HEADER_V1 + CRC_LEN),
        (TAX, 0), (LD_LEN, 0), (JGT_X, 0, "keep", 0), (JEQ_X, 0, 0, "drop"),
        (LDB_ABS, p + 3), (JEQ_K, rule.own_sysid, "drop", 0), (ST_MEM, 0),
        (LDB_ABS, p + 5),
        ("label", "ids"),
    ]
    code += [(JEQ_K, i, "keep", 0) for i in sorted(rule.from_anyone) if i < 256]
    if rule.leader_sysid is not None:
        code += [(JEQ_K, i, "leader", 0) for i in sorted(rule.from_leader) if i < 256]
    code += [(JA, "drop"),
             ("label", "leader"), (LD_MEM, 0), (JEQ_K, rule.leader_sysid or 0, "keep", "drop"),
             ("label", "keep"), (RET_K, KEEP_ALL),
             ("label", "drop"), (RET_K, 0)]
    return _assemble(code)


def attach(sock: socket.socket, rule: ScreenRule) -> bool:
    """Put the rule on the socket (replacing a filter already there). False where the kernel has
    no socket filters (not Linux) or refuses it; the Python screen then does it all."""
    if not sys.platform.startswith("linux"):
        return False
    prog = program(rule)
    insns = ctypes.create_string_buffer(b"".join(struct.pack("HBBI", *ins) for ins in prog))
    fprog = struct.pack("HL", len(prog), ctypes.addressof(insns))  # struct sock_fprog
    try:
        sock.setsockopt(socket.SOL_SOCKET, SO_ATTACH_FILTER, fprog)
    except OSError:
        return False
    return True


def detach(sock: socket.socket) -> None:
    """Take the filter off again (the Python screen alone: tests/benchmarks/bench_ingress.py)."""
    sock.setsockopt(socket.SOL_SOCKET, SO_DETACH_FILTER, 0)


def kernel_drops(sock: socket.socket) -> int:
    """Datagrams the kernel dropped for this socket: the filter's and full-queue drops."""
    try:
        raw = sock.getsockopt(socket.SOL_SOCKET, SO_MEMINFO, 4 * (SK_MEMINFO_DROPS + 1))
    except OSError:
        return 0
    return struct.unpack(f"{SK_MEMINFO_DROPS + 1}I", raw)[SK_MEMINFO_DROPS]
