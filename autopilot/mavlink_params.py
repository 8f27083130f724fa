"""The MAVLink PARAM protocol of one vessel over the one parameter table (param_store.py).

PARAM_REQUEST_LIST / PARAM_REQUEST_READ answered with PARAM_VALUE; every PARAM_SET echoed with
the current value (refused ones with a STATUSTEXT saying why, and counted in rejected_param; a
valid value the disk would not store is not applied, STATUSTEXT ERROR, counted in
param_store_failed);
integers C_CAST (advertised) or BYTEWISE (detected from the value and echoed the same way).

PARAM_REQUEST_LIST is an amplifier (one small request, one PARAM_VALUE per parameter to every
endpoint), so full lists are paced: at most one per ``PARAM_LIST_MIN_INTERVAL_S`` of wall time.
A request inside that interval is not dropped but coalesced into one deferred list, sent by
``poll`` when the interval has passed (counted in param_list_coalesced). A GCS that asks twice
still gets its list; a flood of requests gets one list per interval.

A list is streamed, not sent at once: ``poll`` (every loop tick) sends the next
``PARAM_LIST_PER_TICK`` values, as ArduPilot queues its parameter sends. Sent at once, one list
(86 values packed for every endpoint: 3.6 ms) was a stall of the loop once a second under a
flood of requests, the p99 of its lateness.
"""

from __future__ import annotations

import logging
import math
from collections import Counter, deque
from typing import Callable

from pymavlink.dialects.v20 import common as mav

from autopilot.control.params import ParamError
from autopilot.param_store import ALL_PARAMS, ParamEncoding, ParamStorageError, ParamStore, decode, encode, mav_type

log = logging.getLogger("usv-autopilot")

# Wall-clock spacing of full parameter lists (s): a GCS needs one list per connection; ground
# stations retry after 1-3 s (MAVProxy's fetch_check, QGC's 3 s), so 1 s never delays a real one.
PARAM_LIST_MIN_INTERVAL_S = 1.0
# PARAM_VALUEs sent per loop tick while a list is out (~0.4 ms of packing): 86 in 9 ticks, 0.18 s at 50 Hz.
PARAM_LIST_PER_TICK = 10


class ParamProtocol:
    def __init__(self, store: ParamStore, enc, send: Callable[[object], None], statustext: Callable[..., None],
                 counters: Counter, encoding: ParamEncoding,
                 on_param_change: Callable[[str], None] | None = None) -> None:
        self.store = store
        self.enc = enc
        self.send = send
        self.statustext = statustext
        self.counters = counters
        self.encoding = encoding
        self.on_param_change = on_param_change
        self._last_list_s = -math.inf
        self._list_pending = False
        self._queue: deque[int] = deque()  # indices of the list being streamed

    def request_list(self, now_s: float) -> None:
        """PARAM_REQUEST_LIST at wall time now_s: the list now, or one deferred list (see top)."""
        if now_s - self._last_list_s >= PARAM_LIST_MIN_INTERVAL_S:
            self._start_list(now_s)
        else:
            self.counters["param_list_coalesced"] += 1
            self._list_pending = True

    def poll(self, now_s: float) -> None:
        """Every loop tick: start the deferred list once its interval has passed, and send the
        next PARAM_LIST_PER_TICK values of the list being streamed."""
        if self._list_pending and now_s - self._last_list_s >= PARAM_LIST_MIN_INTERVAL_S:
            self._start_list(now_s)
        for _ in range(min(PARAM_LIST_PER_TICK, len(self._queue))):
            self._param_value(self._queue.popleft())

    def _start_list(self, now_s: float) -> None:
        self._last_list_s, self._list_pending = now_s, False
        self._queue = deque(range(len(ALL_PARAMS)))

    def request_read(self, msg) -> None:
        if msg.param_index >= 0:
            if msg.param_index < len(ALL_PARAMS):
                self._param_value(msg.param_index)
        else:
            self._read_by_name(_pid(msg.param_id))

    def param_set(self, msg) -> None:
        self._param_set(_pid(msg.param_id), msg.param_value, msg.param_type)

    def _param_value(self, index: int, encoding: ParamEncoding | None = None) -> None:
        spec = ALL_PARAMS[index]
        value = encode(spec, self.store.get(spec.name), encoding or self.encoding)
        self.send(self.enc.param_value_encode(spec.name.encode(), value, mav_type(spec), len(ALL_PARAMS), index))

    def _read_by_name(self, name: str) -> None:
        try:
            self._param_value(self.store.index_of(name))
        except ParamError:
            self.counters["rejected_param"] += 1
            self.statustext(f"PARAM {name}: unknown", mav.MAV_SEVERITY_WARNING)

    def _param_set(self, name: str, value: float, ptype: int) -> None:
        try:
            spec = self.store.spec(name)
        except ParamError:
            self.counters["rejected_param"] += 1
            self.statustext(f"PARAM_SET {name}: unknown parameter", mav.MAV_SEVERITY_WARNING)
            return
        enc = self.encoding
        if ptype != mav.MAV_PARAM_TYPE_REAL32 and math.isfinite(value) and value != 0.0 and abs(value) < 1.2e-38:
            # A denormal float in an integer PARAM_SET is an integer's bytes: a BYTEWISE client
            # (MAVSDK, QGC on PX4). Decode and echo in its encoding; integral values are C_CAST.
            enc = ParamEncoding.BYTEWISE
        try:
            self.store.set(spec.name, decode(spec, value, ptype, enc))
            changed = True
        except ParamStorageError as exc:  # valid, but the disk refused it: not applied
            self.counters["param_store_failed"] += 1
            self.statustext(f"PARAM_SET {exc}"[:50], mav.MAV_SEVERITY_ERROR)
            log.error("PARAM_SET %s", exc)
            changed = False
        except ParamError as exc:
            self.counters["rejected_param"] += 1
            self.statustext(f"PARAM_SET refused: {exc}"[:50], mav.MAV_SEVERITY_WARNING)
            changed = False
        self._param_value(self.store.index_of(spec.name), enc)  # always echo the current value
        if changed and self.on_param_change:
            self.on_param_change(spec.name)


def _pid(raw) -> str:
    if isinstance(raw, bytes):
        raw = raw.decode(errors="replace")
    return raw.split("\x00", 1)[0].strip()
