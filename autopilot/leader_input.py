"""The leader's telemetry as the autopilot receives it: GLOBAL_POSITION_INT (+ ATTITUDE
yawspeed) from FOLL_SYSID, fed to a ``LeaderTracker`` under a lock (the MAVLink reader threads
write, the loop reads).

Real time: a message is fed at once, received at the process clock. Lockstep: received at its
own stamp (time_boot_ms: a virtual leader fills it with sim time) and used only from the first
tick after that stamp. Every lockstep autopilot sends SYSTEM_TIME after each tick's telemetry, a
watermark ("all I stamped up to here is sent"); ``advance_to(t)`` waits (bounded) until the
leader's watermark has reached the previous tick, then feeds exactly the messages stamped
before t, in arrival order. Which messages a tick uses is then independent of thread timing,
and a lockstep run is deterministic.

Trust: every fix passes the plausibility gate (leader_gate.py, bounds FOLL_JUMP_M,
FOLL_SPD_MAX_MS, FOLL_ACC_MAX_MSS; disagreement over FS_LEAD_TMO_S). A rejected message is
counted in the vehicle's ``rejected_input`` and by reason (``leader_fields``, ``leader_speed``,
``leader_jump``, ``leader_accel``); the first rejection of a run of rejections and the start of a
disagreement are announced once each (``take_notices()``: the role sends them as STATUSTEXT).
FOLL_SYSID changes start a new tracker (the old vessel's fixes are forgotten; setting it again to
the same vessel is the operator's way to accept a leader that reappeared far away);
FS_LEAD_TMO_S changes the tracker's timeout, LEAD_EXTRAP_S / LEAD_FADE_S its extrapolation.
"""

from __future__ import annotations

import logging
import threading
import time
from collections import Counter
from typing import Callable

from pymavlink.dialects.v20 import common as mav

from autopilot.control import VesselState
from autopilot.geodesy import GeoOrigin
from autopilot.leader_gate import GateLimits, LeaderGate
from autopilot.leader_tracker import LeaderTracker
from autopilot.param_store import ParamStore

log = logging.getLogger("usv-autopilot")
LEADER_MESSAGES = ("GLOBAL_POSITION_INT", "ATTITUDE", "SYSTEM_TIME")  # SYSTEM_TIME: the lockstep watermark
LEADER_MSG_IDS = frozenset(getattr(mav, f"MAVLINK_MSG_ID_{name}") for name in LEADER_MESSAGES)
LOCKSTEP_WAIT_S = 2.0  # wall: longest wait for the leader's watermark of the previous tick
GATE_PARAMS = ("FOLL_JUMP_M", "FOLL_SPD_MAX_MS", "FOLL_ACC_MAX_MSS", "FS_LEAD_TMO_S")


class LeaderInput:
    def __init__(self, store: ParamStore, origin: GeoOrigin, lockstep: bool, clock: Callable[[], float],
                 counters: Counter) -> None:
        self._store = store
        self._origin = origin
        self._lockstep = lockstep
        self._clock = clock  # real time: receive time (s)
        self._counters = counters
        self.lock = threading.RLock()
        self._cv = threading.Condition(self.lock)
        self.tracker = self._new_tracker()
        self._pending: list = []  # lockstep: messages not yet due (stamped at or after the loop's time)
        self._watermark_ns = -1  # lockstep: the leader's latest stamp seen
        self._keeping_pace = True  # lockstep: wait for the watermark (False after a timeout, until it catches up)
        self._prev_ns: int | None = None
        self._notices: list[str] = []  # announcements not yet sent (take_notices)
        self._announced_rejection = False  # the current run of rejections was announced
        self._announced_disagreement = False

    def _new_tracker(self) -> LeaderTracker:
        return LeaderTracker(self._origin, timeout_s=self._store.get("FS_LEAD_TMO_S"),
                             max_extrapolation_s=self._store.get("LEAD_EXTRAP_S"), gate=LeaderGate(self._gate_limits()),
                             fade_s=self._store.get("LEAD_FADE_S"))

    def _gate_limits(self) -> GateLimits:
        return GateLimits(*(self._store.get(n) for n in GATE_PARAMS))

    def accepts(self, msg) -> bool:
        """Is this a leader message (from FOLL_SYSID, of a kind the tracker reads)?"""
        return msg.get_srcSystem() == self._store.get("FOLL_SYSID") and msg.get_type() in LEADER_MESSAGES

    def handle(self, msg) -> None:
        with self.lock:
            if self._lockstep:
                if self._from_the_future(msg):
                    return
                if msg.get_type() != "SYSTEM_TIME":
                    self._pending.append(msg)
                self._watermark_ns = max(self._watermark_ns, msg.time_boot_ms * 1_000_000)
                self._cv.notify_all()
            elif msg.get_type() != "SYSTEM_TIME":  # real time: sent LEAD_LATENCY_S before it arrived
                self._feed(msg, self._clock() - self._store.get("LEAD_LATENCY_S"))

    def _from_the_future(self, msg) -> bool:
        """Lockstep: the leader is never more than a tick ahead of this loop (the plant steps only
        when both answered), so a stamp more than FS_LEAD_TMO_S ahead of this loop's last tick is
        forged; it would stay pending for ever and stop the wait for the true leader's watermark.
        Dropped, counted. (Before the first tick there is no reference: taken.)"""
        if self._prev_ns is None or msg.time_boot_ms * 1_000_000 - self._prev_ns <= self._store.get("FS_LEAD_TMO_S") * 1e9:
            return False
        self._counters["rejected_input"] += 1
        self._counters["leader_future_stamp"] += 1
        return True

    def _feed(self, msg, rx_s: float) -> None:
        if msg.get_type() == "GLOBAL_POSITION_INT":
            ok = self.tracker.on_global_position_int(rx_s, msg.lat, msg.lon, msg.vx, msg.vy, msg.hdg)
        else:
            ok = self.tracker.on_attitude(rx_s, msg.yawspeed)
        if not ok:
            why = self.tracker.last_rejection
            self._counters["rejected_input"] += 1
            self._counters[f"leader_{why.reason}"] += 1
            if why.reason != "fields" and not self._announced_rejection:
                self._announced_rejection = True
                self._notices.append(f"leader fix rejected: {why.detail}")
                log.warning("leader %d: fix rejected (%s); rejections go on being counted, not logged",
                            self._store.get("FOLL_SYSID"), why.detail)

    def advance_to(self, now_ns: int, stop: threading.Event) -> None:
        """Lockstep, at the start of the tick at sim time now_ns: wait for the leader's watermark
        of the previous tick, then feed the messages stamped before now_ns."""
        with self.lock:
            if self._prev_ns is not None and self._keeping_pace:
                end = time.monotonic() + LOCKSTEP_WAIT_S
                while self._watermark_ns < self._prev_ns and not stop.is_set():
                    left = end - time.monotonic()
                    if left <= 0:
                        self._keeping_pace = False
                        log.info("lockstep: leader %d is not keeping pace; not waiting for it",
                                 self._store.get("FOLL_SYSID"))
                        break
                    self._cv.wait(left)
            elif self._prev_ns is not None and self._watermark_ns >= self._prev_ns:
                self._keeping_pace = True
            self._prev_ns = now_ns
            due = [m for m in self._pending if m.time_boot_ms * 1_000_000 < now_ns]
            if due:
                self._pending = [m for m in self._pending if m.time_boot_ms * 1_000_000 >= now_ns]
                for m in due:
                    self._feed(m, m.time_boot_ms * 1e-3)

    def snapshot(self, now_s: float) -> tuple[VesselState | None, float]:
        """(leader estimate at now_s or None when stale or disputed, age of the last fix in s)."""
        with self.lock:
            gate = self.tracker.gate
            if not gate.in_episode(now_s):
                self._announced_rejection = self._announced_disagreement = False
            elif gate.disagreeing(now_s) and not self._announced_disagreement:
                self._announced_disagreement = True
                self._notices.append("leader fixes disagree: leader lost")
                log.warning("leader %d: fixes rejected for over FS_LEAD_TMO_S: treated as lost",
                            self._store.get("FOLL_SYSID"))
            return self.tracker.estimate(now_s), self.tracker.age_s(now_s)

    def last_motion(self, now_s: float) -> VesselState | None:
        """The last accepted fix extrapolated without bound (the "continue" failsafe), or None."""
        with self.lock:
            return self.tracker.last_motion(now_s)

    def take_notices(self) -> list[str]:
        """Announcements for the operator since the last call (STATUSTEXT WARNING)."""
        with self.lock:
            out, self._notices = self._notices, []
            return out

    def on_param_change(self, name: str) -> None:
        with self.lock:
            if name == "FS_LEAD_TMO_S":
                self.tracker.timeout_s = self._store.get("FS_LEAD_TMO_S")
            elif name == "LEAD_EXTRAP_S":
                self.tracker.max_extrapolation_s = self._store.get("LEAD_EXTRAP_S")
            elif name == "LEAD_FADE_S":
                self.tracker.fade_s = self._store.get("LEAD_FADE_S")
            if name in GATE_PARAMS:
                self.tracker.gate.limits = self._gate_limits()
            if name == "FOLL_SYSID":  # a different vessel: forget the old one's fixes
                self.tracker = self._new_tracker()
                self._pending, self._watermark_ns, self._keeping_pace = [], -1, True
