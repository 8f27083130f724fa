"""The MAVLink mission protocol, vehicle side, for the leader's mission (mission.py).

Upload:   GCS MISSION_COUNT(n) -> we MISSION_REQUEST_INT(0) ... (n-1), each answered with a
          MISSION_ITEM_INT (or a MISSION_ITEM) -> we MISSION_ACK(ACCEPTED) and store the mission.
          A request not answered within ITEM_TIMEOUT_S is re-sent, at most ITEM_RETRIES times;
          then the upload is abandoned with MISSION_ACK(OPERATION_CANCELLED) (the protocol's
          timeouts; the stored mission is untouched). An item out of sequence is answered by
          re-requesting the expected one; an item we cannot fly ends the upload with the
          matching MAV_MISSION_RESULT (UNSUPPORTED for a command other than NAV_WAYPOINT,
          UNSUPPORTED_FRAME, INVALID_PARAM5_X / PARAM6_Y for a bad latitude / longitude) and a
          STATUSTEXT. Item 0 is home (ArduPilot numbering): accepted, not flown.
Download: MISSION_REQUEST_LIST -> MISSION_COUNT(1 + N); MISSION_REQUEST_INT(seq) -> MISSION_ITEM_INT
          (MISSION_REQUEST -> MISSION_ITEM); item 0 is the current home.
Clear:    MISSION_CLEAR_ALL -> MISSION_ACK(ACCEPTED).
Progress: MISSION_CURRENT at 1 Hz and on every change (seq, total N, mission_state);
          MISSION_ITEM_REACHED(seq) when the leader passes a waypoint (``reached``).
Only mission_type MISSION: fence and rally uploads get MAV_MISSION_UNSUPPORTED, their
downloads an empty list. Clocks are wall-clock (the GCS's are), also in lockstep.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass
from typing import Callable

from pymavlink.dialects.v20 import common as mav

from autopilot.mission import MAX_ITEMS, Mission, MissionItem, MissionState

ITEM_TIMEOUT_S = 1.5
ITEM_RETRIES = 5
CURRENT_INTERVAL_S = 1.0
GLOBAL_FRAMES = {mav.MAV_FRAME_GLOBAL, mav.MAV_FRAME_GLOBAL_RELATIVE_ALT, mav.MAV_FRAME_GLOBAL_INT,
                 mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT}


@dataclass
class _Upload:
    peer: tuple[int, int]
    count: int
    items: list
    next_seq: int = 0
    sent_s: float = 0.0
    retries: int = 0


class MissionProtocol:
    def __init__(self, mission: Mission, enc, send: Callable[[object], None], statustext: Callable[..., None],
                 counters: Counter, home: Callable[[], tuple[float, float] | None]) -> None:
        self.mission = mission
        self.enc = enc
        self.send = send
        self.statustext = statustext
        self.counters = counters
        self.home = home
        self._up: _Upload | None = None
        self._current_sent_s = -math.inf

    # --- incoming ------------------------------------------------------------------------
    def handle(self, msg, wall_s: float) -> None:
        t = msg.get_type()
        peer = (msg.get_srcSystem(), msg.get_srcComponent())
        mtype = getattr(msg, "mission_type", mav.MAV_MISSION_TYPE_MISSION)
        if t == "MISSION_REQUEST_LIST":
            self.send(self.enc.mission_count_encode(*peer, self._count() if mtype == 0 else 0, mtype))
        elif t in ("MISSION_REQUEST_INT", "MISSION_REQUEST"):
            self._send_item(peer, msg.seq, t == "MISSION_REQUEST_INT", mtype)
        elif mtype != mav.MAV_MISSION_TYPE_MISSION and t in ("MISSION_COUNT", "MISSION_CLEAR_ALL"):
            self._ack(peer, mav.MAV_MISSION_UNSUPPORTED, mtype)
        elif t == "MISSION_COUNT":
            self._start_upload(peer, msg.count, wall_s)
        elif t in ("MISSION_ITEM_INT", "MISSION_ITEM"):
            self._item(peer, msg, t == "MISSION_ITEM_INT", wall_s)
        elif t == "MISSION_CLEAR_ALL":
            self._up = None
            self.mission.clear()
            self.statustext("mission cleared")
            self._ack(peer, mav.MAV_MISSION_ACCEPTED)
            self.send_current()
        elif t == "MISSION_SET_CURRENT":
            if self.set_current(msg.seq):
                self.send_current()

    def _ack(self, peer, result: int, mtype: int = mav.MAV_MISSION_TYPE_MISSION) -> None:
        self.send(self.enc.mission_ack_encode(peer[0], peer[1], result, mtype))

    def _count(self) -> int:
        return 1 + len(self.mission.items)

    # --- upload --------------------------------------------------------------------------
    def _start_upload(self, peer, count: int, wall_s: float) -> None:
        if self._up is not None and self._up.peer != peer:
            self._ack(peer, mav.MAV_MISSION_DENIED)  # another GCS is uploading now
            return
        if count > MAX_ITEMS + 1:
            self._ack(peer, mav.MAV_MISSION_NO_SPACE)
            return
        if count <= 1:  # nothing, or home only: an empty mission
            self._up = None
            self.mission.replace([])
            self._ack(peer, mav.MAV_MISSION_ACCEPTED)
            self.send_current()
            return
        self._up = _Upload(peer, count, [])
        self._request(wall_s)

    def _request(self, wall_s: float) -> None:
        up = self._up
        up.sent_s = wall_s
        self.send(self.enc.mission_request_int_encode(up.peer[0], up.peer[1], up.next_seq))

    def _item(self, peer, msg, is_int: bool, wall_s: float) -> None:
        up = self._up
        if up is None or up.peer != peer:
            self.counters["rejected_mission"] += 1
            return
        if msg.seq != up.next_seq:
            if msg.seq > up.next_seq:
                self._request(wall_s)  # a gap: ask again for the one we need
            return  # an earlier item again (our retry crossed the answer): ignore
        if msg.seq > 0:
            item, error = self._parse(msg, is_int)
            if error is not None:
                self._up = None
                self.counters["rejected_mission"] += 1
                self._ack(peer, error)
                return
            up.items.append(item)
        up.next_seq, up.retries = up.next_seq + 1, 0
        if up.next_seq < up.count:
            self._request(wall_s)
            return
        self._up = None
        self.mission.replace(up.items)
        self.statustext(f"mission: {len(up.items)} waypoints stored")
        self._ack(peer, mav.MAV_MISSION_ACCEPTED)
        self.send_current()

    def _parse(self, msg, is_int: bool) -> tuple[MissionItem | None, int | None]:
        if msg.command != mav.MAV_CMD_NAV_WAYPOINT:
            self.statustext(f"mission item {msg.seq}: command {msg.command} not supported", mav.MAV_SEVERITY_WARNING)
            return None, mav.MAV_MISSION_UNSUPPORTED
        if msg.frame not in GLOBAL_FRAMES:
            self.statustext(f"mission item {msg.seq}: frame {msg.frame} not supported", mav.MAV_SEVERITY_WARNING)
            return None, mav.MAV_MISSION_UNSUPPORTED_FRAME
        lat, lon = (msg.x * 1e-7, msg.y * 1e-7) if is_int else (msg.x, msg.y)
        if not (math.isfinite(lat) and -90.0 <= lat <= 90.0):
            return None, mav.MAV_MISSION_INVALID_PARAM5_X
        if not (math.isfinite(lon) and -180.0 <= lon <= 180.0):
            return None, mav.MAV_MISSION_INVALID_PARAM6_Y
        return MissionItem(lat, lon, float(msg.z), msg.frame, msg.param1, msg.param2, msg.param3, msg.param4,
                           msg.autocontinue), None

    def tick(self, wall_s: float) -> None:
        """Retries of the upload's requests; MISSION_CURRENT at 1 Hz."""
        up = self._up
        if up is not None and wall_s - up.sent_s > ITEM_TIMEOUT_S:
            if up.retries >= ITEM_RETRIES:
                self._up = None
                self.statustext("mission upload timed out: stored mission kept", mav.MAV_SEVERITY_WARNING)
                self._ack(up.peer, mav.MAV_MISSION_OPERATION_CANCELLED)
            else:
                up.retries += 1
                self._request(wall_s)
        if wall_s - self._current_sent_s >= CURRENT_INTERVAL_S:
            self._current_sent_s = wall_s
            self.send_current()

    # --- download and progress -----------------------------------------------------------
    def _send_item(self, peer, seq: int, as_int: bool, mtype: int) -> None:
        if mtype != mav.MAV_MISSION_TYPE_MISSION or not 0 <= seq < self._count():
            self._ack(peer, mav.MAV_MISSION_INVALID_SEQUENCE, mtype)
            return
        if seq == 0:
            lat, lon = self.home() or (0.0, 0.0)
            it = MissionItem(lat, lon, 0.0, mav.MAV_FRAME_GLOBAL_RELATIVE_ALT, 0.0, 0.0, 0.0, 0.0, 1)  # at the surface
        else:
            it = self.mission.items[seq - 1]
        current = int(seq == self.mission.current)
        if as_int:
            self.send(self.enc.mission_item_int_encode(*peer, seq, _int_frame(it.frame), mav.MAV_CMD_NAV_WAYPOINT,
                                                       current, it.autocontinue, it.param1, it.param2, it.param3,
                                                       it.param4, int(round(it.lat_deg * 1e7)),
                                                       int(round(it.lon_deg * 1e7)), it.alt_m))
        else:
            self.send(self.enc.mission_item_encode(*peer, seq, _float_frame(it.frame), mav.MAV_CMD_NAV_WAYPOINT,
                                                   current, it.autocontinue, it.param1, it.param2, it.param3, it.param4,
                                                   it.lat_deg, it.lon_deg, it.alt_m))

    def set_current(self, seq: int) -> bool:
        return self.mission.set_current(seq)

    def send_current(self) -> None:
        m = self.mission
        total = len(m.items) if m.items else 65535
        self.send(self.enc.mission_current_encode(m.current, total, int(m.state)))

    def reached(self, seq: int) -> None:
        self.send(self.enc.mission_item_reached_encode(seq))
        self.send_current()

    def state_changed(self, state: MissionState) -> None:
        self.mission.state = state
        self.send_current()


def _int_frame(frame: int) -> int:
    return {mav.MAV_FRAME_GLOBAL: mav.MAV_FRAME_GLOBAL_INT,
            mav.MAV_FRAME_GLOBAL_RELATIVE_ALT: mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT}.get(frame, frame)


def _float_frame(frame: int) -> int:
    return {mav.MAV_FRAME_GLOBAL_INT: mav.MAV_FRAME_GLOBAL,
            mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT: mav.MAV_FRAME_GLOBAL_RELATIVE_ALT}.get(frame, frame)


def refuse_missions(enc, send, statustext, counters, msg, t: str) -> None:
    """The mission protocol of a vessel that flies no missions (a follower, a virtual leader):
    an empty list on request; uploads and clears refused with MAV_MISSION_UNSUPPORTED."""
    if t == "MISSION_REQUEST_LIST":
        send(enc.mission_count_encode(msg.get_srcSystem(), msg.get_srcComponent(), 0, getattr(msg, "mission_type", 0)))
    elif t in ("MISSION_COUNT", "MISSION_CLEAR_ALL", "MISSION_ITEM", "MISSION_ITEM_INT"):
        counters["rejected_mission"] += 1
        statustext("missions: only a leader flies missions", mav.MAV_SEVERITY_WARNING)
        send(enc.mission_ack_encode(msg.get_srcSystem(), msg.get_srcComponent(), mav.MAV_MISSION_UNSUPPORTED,
                                    getattr(msg, "mission_type", 0)))
