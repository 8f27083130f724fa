"""MAVLink 2 signing timestamps of what this vessel receives: one store for every endpoint of
the vessel, persisted across restarts (MAVLink 2 signing spec, "Timestamp handling").

A frame is accepted when its timestamp is newer than the last authentic one of its stream
(link id, system, component) — whichever endpoint it came in on, so a frame captured on the GCS
port and replayed to a peer port is a replay too. A stream never seen is accepted unless it is
more than ``NEW_STREAM_WINDOW`` behind the newest timestamp seen. The store is written to
``path`` (JSON, atomically) at most every ``SAVE_INTERVAL_S`` while authentic frames arrive and
at close, and read back at start, so a frame captured before a restart stays a replay after it.
A kill -9 can lose the last SAVE_INTERVAL_S of updates: a frame captured in that second and
replayed after the restart would pass; the spec accepts the same bound (its "store at shutdown").
"""

from __future__ import annotations

import json
import logging
import math
import threading
import time
from pathlib import Path

from autopilot.atomic_file import write_text_atomic

log = logging.getLogger("usv-autopilot")

NEW_STREAM_WINDOW = 6_000_000  # 10 us units: one minute (the spec's suggestion)
SAVE_INTERVAL_S = 1.0
EPOCH_2015_S = 1420070400


def now_timestamp() -> int:
    """The signing clock: 10 us units since 1 January 2015 (GMT)."""
    return int((time.time() - EPOCH_2015_S) * 100_000)


class SigningStore:
    def __init__(self, path: Path | None = None, now: int | None = None) -> None:
        self.path = path
        self.streams: dict[tuple[int, int, int], int] = {}
        self.timestamp = now_timestamp() if now is None else now
        self._lock = threading.Lock()
        self._saved_at = -math.inf
        self._dirty = False
        self._load()

    def _load(self) -> None:
        if self.path is None or not self.path.exists():
            return
        try:
            doc = json.loads(self.path.read_text())
            self.streams = {tuple(int(x) for x in k.split(",")): int(v) for k, v in doc["streams"].items()}
            self.timestamp = max(self.timestamp, int(doc["timestamp"]), *self.streams.values())
        except (OSError, ValueError, KeyError, TypeError, AttributeError) as exc:
            # unreadable: start from the clock; a replay older than a minute is still refused
            log.warning("signing timestamps %s unreadable (%s); starting from the clock", self.path, exc)
            self.streams = {}

    def accept(self, stream: tuple[int, int, int], timestamp: int) -> bool:
        """An authentic frame's timestamp: True (and remembered) unless it is a replay."""
        with self._lock:
            last = self.streams.get(stream)
            if last is not None and timestamp <= last:
                return False
            if last is None and timestamp + NEW_STREAM_WINDOW < self.timestamp:
                return False
            self.streams[stream] = timestamp
            self.timestamp = max(self.timestamp, timestamp)
            self._dirty = True
        if time.monotonic() - self._saved_at >= SAVE_INTERVAL_S:
            self.save()
        return True

    def save(self) -> None:
        if self.path is None:
            return
        with self._lock:
            if not self._dirty:
                return
            doc = {"timestamp": self.timestamp, "streams": {",".join(map(str, k)): v for k, v in self.streams.items()}}
            self._dirty = False
            self._saved_at = time.monotonic()
        try:
            write_text_atomic(self.path, json.dumps(doc, sort_keys=True) + "\n")
        except OSError as exc:  # a full or read-only disk: signing goes on from memory
            log.warning("signing timestamps not saved (%s)", exc)
