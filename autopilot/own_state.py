"""The vessel's own state as the autopilot receives it (usv/<id>/state, from the plant or the
boat's drivers): decoded, checked, the latest kept with its receive time.

``on_sample`` takes the zenoh sample: one whose typed envelope is not a VesselState
(zenoh_link.payload_encoding) is counted in ``rejected`` and rejected_wrong_type and never decoded.
A payload that does not parse is counted in ``rejected``; one with the wrong schema version or
vessel id, or a non-finite pose or velocity, is counted there and in the vehicle's
``rejected_input`` (SYS_STATUS). ``event`` is set on every accepted state (the lockstep pacer
waits on it). Written from the zenoh thread, read by the loop; for vessels hosted together in
real time (host_many.py) the loop thread pulls the samples itself just before each tick, so the
receive time is when the tick took the state (at most one period after it arrived).
"""

from __future__ import annotations

import math
import threading
from collections import Counter
from typing import Callable

from autopilot.control import VesselState
from autopilot.msgs import SCHEMA_VERSION
from autopilot.msgs import VesselState as VesselStateMsg


class OwnStateInput:
    def __init__(self, sysid: int, clock: Callable[[], float], counters: Counter) -> None:
        self.sysid = sysid
        self._clock = clock
        self._counters = counters
        self._lock = threading.Lock()
        self.msg: VesselStateMsg | None = None
        self.rx_s = -math.inf  # clock() when msg arrived
        self.payload = b""  # msg as it arrived (the loop records these bytes: no re-encoding)
        self.rejected = 0
        self.event = threading.Event()
        from autopilot.zenoh_link import payload_encoding

        self._encoding = payload_encoding("VesselState")

    def on_sample(self, sample) -> None:
        if sample.encoding != self._encoding:
            self.rejected += 1
            self._counters["rejected_input"] += 1
            self._counters["rejected_wrong_type"] += 1
            return
        self.on_payload(sample.payload.to_bytes())

    def on_payload(self, payload: bytes) -> None:
        try:
            m = VesselStateMsg.FromString(payload)
        except Exception:  # noqa: BLE001 - any decode error is a bad payload
            self.rejected += 1
            return
        vals = (m.x_n_m, m.y_e_m, m.psi_rad, m.u_ms, m.v_ms, m.r_rads)
        if m.schema_version != SCHEMA_VERSION or m.vessel_id != self.sysid or not all(map(math.isfinite, vals)):
            self.rejected += 1
            self._counters["rejected_input"] += 1
            return
        with self._lock:
            self.msg, self.payload = m, payload
            self.rx_s = self._clock()
        self.event.set()

    def latest(self) -> tuple[VesselStateMsg | None, float]:
        """(last accepted message or None, its receive time)."""
        return self.latest_with_payload()[:2]

    def latest_with_payload(self) -> tuple[VesselStateMsg | None, float, bytes]:
        """latest() and the message's bytes as they arrived, taken together."""
        with self._lock:
            return self.msg, self.rx_s, self.payload


def as_vessel_state(m: VesselStateMsg | None) -> VesselState | None:
    """The controller's view of a VesselState message (None stays None)."""
    if m is None:
        return None
    return VesselState(m.x_n_m, m.y_e_m, m.psi_rad, m.u_ms, m.v_ms, m.r_rads)
