"""Fuzzed MAVLink 2 frames for the reliability suite: well-formed frames of every common message
with random (and hostile: NaN, inf, extremes, wrong target) field values, frames with flipped bits,
truncated frames and plain noise. Deterministic from a seed."""

from __future__ import annotations

import math
import os

os.environ.setdefault("MAVLINK20", "1")

import numpy as np
from pymavlink.dialects.v20 import common as mav

INT_RANGES = {"int8_t": (-128, 127), "uint8_t": (0, 255), "int16_t": (-2**15, 2**15 - 1), "uint16_t": (0, 2**16 - 1),
              "int32_t": (-2**31, 2**31 - 1), "uint32_t": (0, 2**32 - 1), "int64_t": (-2**63, 2**63 - 1),
              "uint64_t": (0, 2**64 - 1)}
HOSTILE_FLOATS = (math.nan, math.inf, -math.inf, 3.4e38, -3.4e38, 1e-45, 0.0, -0.0)
SKIP = {"FILE_TRANSFER_PROTOCOL"}  # answered by a NAK to whoever asks: fuzzed separately if at all


def _scalar(rng, ftype: str, name: str, sysids: tuple[int, ...]):
    if name in ("target_system",):
        return int(rng.choice(sysids))
    if ftype in ("float", "double"):
        return float(rng.choice(HOSTILE_FLOATS)) if rng.random() < 0.3 else float(rng.normal(0, 10 ** rng.integers(0, 9)))
    if ftype == "char":
        return bytes(rng.integers(0, 256, 1, dtype=np.uint8))
    lo, hi = INT_RANGES[ftype]
    if rng.random() < 0.3:
        return int(rng.choice([lo, hi, 0, 1]))
    return int(rng.integers(max(lo, -2**62), min(hi, 2**62)))


def random_message(rng, sysids: tuple[int, ...]):
    cls = mav.mavlink_map[int(rng.choice(MSG_IDS))]
    args = []
    for name, ftype, n in zip(cls.fieldnames, cls.fieldtypes, cls.array_lengths):
        if ftype == "char":
            k = int(rng.integers(0, max(n, 1) + 1))
            args.append(bytes(rng.integers(32, 127, k, dtype=np.uint8)))
        elif n:
            args.append([_scalar(rng, ftype, name, sysids) for _ in range(n)])
        else:
            args.append(_scalar(rng, ftype, name, sysids))
    return cls(*args)


MSG_IDS = [i for i, c in mav.mavlink_map.items() if c.msgname not in SKIP]


def frames(seed: int, count: int, src_sysids=(255, 1, 8, 7), target_sysids=(0, 7, 8, 255)) -> list[bytes]:
    """count frames: ~60 % well-formed random messages, 20 % with a flipped bit, 10 % truncated,
    10 % noise (some starting with the MAVLink 2 magic)."""
    rng = np.random.default_rng(seed)
    encoders = {s: mav.MAVLink(None, srcSystem=s, srcComponent=int(rng.integers(0, 256))) for s in src_sysids}
    out = []
    while len(out) < count:
        kind = rng.random()
        if kind < 0.9:
            enc = encoders[int(rng.choice(src_sysids))]
            try:
                raw = bytearray(random_message(rng, target_sysids).pack(enc))
            except Exception:  # noqa: BLE001 - a value pymavlink itself cannot pack: skip it
                continue
            if 0.6 <= kind < 0.8:
                i = int(rng.integers(0, len(raw)))
                raw[i] ^= 1 << int(rng.integers(0, 8))
            elif kind >= 0.8:
                raw = raw[: int(rng.integers(1, len(raw)))]
            out.append(bytes(raw))
        else:
            noise = bytes(rng.integers(0, 256, int(rng.integers(1, 280)), dtype=np.uint8))
            out.append((b"\xfd" + noise) if rng.random() < 0.5 else noise)
    return out
