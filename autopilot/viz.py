"""Viewer channels: one vessel's pose, hull, slot and log in Foxglove's published schemas
(``foxglove-schemas-protobuf``), beside the project's own ``usv.v1`` channels, which stay as
they are. ``VesselViz`` builds them (pure); ``ViewerFeed`` hands them to injected outputs: the
autopilot's MCAP and zenoh ``viz/<topic>`` (what ``usv-swarm --foxglove`` serves live,
gcs_tools/foxglove_live.py).

Topics (per vessel <id>; the same names in the MCAP and in the live view):
  usv/<id>/fix    foxglove.LocationFix      own position (lat/lon deg), heading (rad from north,
                                            clockwise) and ENU velocity: the map panel
  usv/<id>/tf     foxglove.FrameTransforms  map -> usv_<id>: the hull's pose for the 3D panel
  usv/<id>/scene  foxglove.SceneUpdate      the hull (a box, frame-locked to usv_<id>), its control
                                            point, and the point it is driven to (the formation
                                            slot; the hold point or the path point), in map
  usv/<id>/log    foxglove.Log              every STATUSTEXT the vessel sends: mode changes,
                                            failsafes and their end, arming, pre-arm refusals ...

Rates: fix, tf and scene at ``VIZ_RATE_HZ`` (10 Hz) of sim time, the GLOBAL_POSITION_INT stream's
default rate, decimated from the loop (50 Hz) so the loop builds no more than it needs; log for
every STATUSTEXT (in the tick that sends it, or the next one for another thread's: ViewerFeed).
The messages are built into objects kept for the whole run (one per topic, fields overwritten):
no schema object is allocated per tick.

Frames: ``map`` is ENU (x east, y north, z up: ROS REP-103/105, Foxglove's 3D default) at the
local frame's geodetic origin; ``usv_<id>`` is the hull's body frame FLU (x forward, y left, z up).
From the project's NED (x north, y east, psi from north clockwise): x_enu = y_e, y_enu = x_n,
yaw_enu = pi/2 - psi.

Time: every message's ``timestamp`` is sim time (ns since the run's t = 0, as ``stamp_ns`` and the
MCAP publish_time); the MCAP log_time is the wall clock (ns since the Unix epoch), as on every
other channel, because that is the time a viewer's timeline shows (Foxglove orders by log time by
default and plays the channels of every file of a run together on it). In a real-time run the two
advance together; in lockstep (faster than real time) they differ, and both are written: choose
"header timestamp" ordering in Foxglove to play on sim time. The live view stamps log_time with
the bridge's wall clock on arrival. No message carries a wall-clock field, so a lockstep run's viewer
channels are deterministic like the others (gcs_tools.logs.content_digest).
"""

from __future__ import annotations

import math
import threading
from collections import deque
from collections.abc import Callable

from foxglove_schemas_protobuf.Color_pb2 import Color
from foxglove_schemas_protobuf.CubePrimitive_pb2 import CubePrimitive
from foxglove_schemas_protobuf.FrameTransform_pb2 import FrameTransform
from foxglove_schemas_protobuf.FrameTransforms_pb2 import FrameTransforms
from foxglove_schemas_protobuf.LocationFix_pb2 import LocationFix
from foxglove_schemas_protobuf.Log_pb2 import Log
from foxglove_schemas_protobuf.SceneEntity_pb2 import SceneEntity
from foxglove_schemas_protobuf.SceneEntityDeletion_pb2 import SceneEntityDeletion
from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate
from foxglove_schemas_protobuf.SpherePrimitive_pb2 import SpherePrimitive

MAP_FRAME = "map"
MAVLINK_MSG_ID_STATUSTEXT = 253
MAV_SEVERITY_WARNING = 4
VIZ_RATE_HZ = 10.0
VIZ_PERIOD_NS = int(1e9 / VIZ_RATE_HZ)
# The hull as drawn (a marker, not the model: eq. (1) has no dimensions), sized to the 5-10 m slots
HULL_DRAW_LENGTH_M, HULL_DRAW_BEAM_M, HULL_DRAW_HEIGHT_M = 3.0, 1.2, 0.6
POINT_DRAW_DIAMETER_M = 0.5

# topic suffix -> schema: what a viewer bridge needs to advertise a channel it did not build
SCHEMA_OF_SUFFIX = {"fix": LocationFix, "tf": FrameTransforms, "scene": SceneUpdate, "log": Log}

# MAV_SEVERITY (0 EMERGENCY ... 7 DEBUG) -> foxglove.Log.Level
LOG_LEVEL_OF_SEVERITY = (Log.FATAL, Log.FATAL, Log.FATAL, Log.ERROR, Log.WARNING, Log.INFO, Log.INFO, Log.DEBUG)


def body_frame(vessel_id: int, truth: bool = False) -> str:
    """The hull's frame: usv_<id> as its autopilot knows it, usv_<id>_truth as the plant moves it."""
    return f"usv_{vessel_id}" + ("_truth" if truth else "")


def topic(vessel_id: int, suffix: str, prefix: str = "") -> str:
    return f"{prefix}usv/{vessel_id}/{suffix}"


def enu_of_ned(x_n_m: float, y_e_m: float) -> tuple[float, float]:
    return y_e_m, x_n_m


def yaw_enu_rad(psi_rad: float) -> float:
    """Yaw about ENU's z (from east, counter-clockwise) of a NED heading psi (from north, clockwise)."""
    return math.pi / 2.0 - psi_rad


def _set_time(ts, sim_ns: int) -> None:
    ts.seconds, ts.nanos = divmod(max(int(sim_ns), 0), 1_000_000_000)


def _color(r: float, g: float, b: float, a: float = 1.0) -> Color:
    return Color(r=r, g=g, b=b, a=a)


HULL_COLOR, POINT_COLOR, SLOT_COLOR = _color(0.1, 0.4, 0.9, 0.9), _color(0.9, 0.9, 0.1), _color(0.1, 0.8, 0.2, 0.8)


class VesselViz:
    """One vessel's viewer messages, kept across ticks; ``pose`` / ``setpoint`` / ``log`` fill
    them and return them for writing (serialize before the next call)."""

    def __init__(self, vessel_id: int, cp_offset_m: float = 0.0, truth: bool = False) -> None:
        """``truth``: the plant's view (topics plant/usv/<id>/..., frame usv_<id>_truth), so that
        its files and the autopilots' open together without two sources for one frame."""
        self.vessel_id = vessel_id
        frame = self._frame = body_frame(vessel_id, truth)
        self.topics = {s: topic(vessel_id, s, "plant/" if truth else "") for s in SCHEMA_OF_SUFFIX}
        self.fix = LocationFix(frame_id=frame, position_covariance_type=LocationFix.UNKNOWN)
        self.tf = FrameTransforms(transforms=[FrameTransform(parent_frame_id=MAP_FRAME, child_frame_id=frame)])
        self.scene = SceneUpdate(entities=[self._hull_entity(frame, cp_offset_m), self._slot_entity()])
        self.scene_no_slot = SceneUpdate(entities=[self._hull_entity(frame, cp_offset_m)],
                                         deletions=[SceneEntityDeletion(type=SceneEntityDeletion.MATCHING_ID,
                                                                        id=f"{frame}/slot")])
        self.log_msg = Log(name=f"usv {vessel_id}")
        self._next_ns: int | None = None

    def _hull_entity(self, frame: str, cp_offset_m: float) -> SceneEntity:
        hull = CubePrimitive(color=HULL_COLOR)
        hull.size.x, hull.size.y, hull.size.z = HULL_DRAW_LENGTH_M, HULL_DRAW_BEAM_M, HULL_DRAW_HEIGHT_M
        hull.pose.orientation.w = 1.0
        cp = SpherePrimitive(color=POINT_COLOR)
        cp.size.x = cp.size.y = cp.size.z = POINT_DRAW_DIAMETER_M
        cp.pose.position.x = cp_offset_m  # eq. (2): the control point, d ahead on the hull's axis
        cp.pose.orientation.w = 1.0
        return SceneEntity(frame_id=frame, id=f"{frame}/hull", frame_locked=True, cubes=[hull], spheres=[cp])

    def _slot_entity(self) -> SceneEntity:
        slot = SpherePrimitive(color=SLOT_COLOR)
        slot.size.x = slot.size.y = slot.size.z = POINT_DRAW_DIAMETER_M * 1.5
        slot.pose.orientation.w = 1.0
        return SceneEntity(frame_id=MAP_FRAME, id=f"{self._frame}/slot", spheres=[slot])

    def due(self, sim_ns: int) -> bool:
        """True once per VIZ_PERIOD_NS of sim time (and again at once if the clock went back)."""
        if self._next_ns is not None and self._next_ns - VIZ_PERIOD_NS <= sim_ns < self._next_ns:
            return False
        self._next_ns = (sim_ns // VIZ_PERIOD_NS + 1) * VIZ_PERIOD_NS
        return True

    def pose(self, sim_ns: int, lat_deg: float, lon_deg: float, x_n_m: float, y_e_m: float, psi_rad: float,
             u_ms: float, v_ms: float) -> tuple[LocationFix, FrameTransforms]:
        """The fix and the transform of one own state (NED, body velocities)."""
        fix = self.fix
        _set_time(fix.timestamp, sim_ns)
        fix.latitude, fix.longitude, fix.heading = lat_deg, lon_deg, psi_rad
        c, s = math.cos(psi_rad), math.sin(psi_rad)
        fix.velocity.x, fix.velocity.y = u_ms * s + v_ms * c, u_ms * c - v_ms * s  # body -> NED, east / north
        t = self.tf.transforms[0]
        _set_time(t.timestamp, sim_ns)
        t.translation.x, t.translation.y = enu_of_ned(x_n_m, y_e_m)
        half = 0.5 * yaw_enu_rad(psi_rad)
        t.rotation.z, t.rotation.w = math.sin(half), math.cos(half)
        return fix, self.tf

    def setpoint(self, sim_ns: int, point_ned: tuple[float, float] | None) -> SceneUpdate:
        """The scene: the hull, and the point the control point is driven to (None: no target)."""
        scene = self.scene if point_ned is not None else self.scene_no_slot
        for e in scene.entities:
            _set_time(e.timestamp, sim_ns)
        for d in scene.deletions:
            _set_time(d.timestamp, sim_ns)
        if point_ned is not None:
            p = scene.entities[1].spheres[0].pose.position
            p.x, p.y = enu_of_ned(*point_ned)
        return scene

    def set_cp_offset(self, cp_offset_m: float) -> None:
        for scene in (self.scene, self.scene_no_slot):
            scene.entities[0].spheres[0].pose.position.x = cp_offset_m

    def log(self, sim_ns: int, severity: int, text: str) -> Log:
        return fill_log(self.log_msg, sim_ns, severity, text)


def fill_log(m: Log, sim_ns: int, severity: int, text: str) -> Log:
    """``m`` (a kept foxglove.Log) as one entry: MAV_SEVERITY ``severity``, sim time ``sim_ns``."""
    _set_time(m.timestamp, sim_ns)
    m.level = LOG_LEVEL_OF_SEVERITY[severity] if 0 <= severity < len(LOG_LEVEL_OF_SEVERITY) else Log.UNKNOWN
    m.message = text
    return m


class ViewerFeed:
    """One vessel's viewer channels to its outputs: ``write(topic, msg, sim_ns, wall_ns, data)``
    (the recorder) and ``publish(topic, data, schema name)`` (zenoh; None until set).

    STATUSTEXTs are taken from the vessel's outgoing MAVLink (``tap``, any thread) and written by
    the loop, stamped with a tick's sim time: those the loop's own thread sends in the tick that
    sends them; those of other threads (a GCS's command, the plant seen gone) in the tick that
    starts after them (``start_tick``: queued before it). So a lockstep run's log is
    deterministic (what other threads cause is timed by them anyway), and a text that another
    thread sends after the last tick of a run (the plant's end announced) is not in the file."""

    def __init__(self, vessel_id: int, cp_offset_m: float, write: Callable,
                 publish: Callable[[str, bytes, str], None] | None = None) -> None:
        self.viz = VesselViz(vessel_id, cp_offset_m)
        self.write, self.publish = write, publish
        self._queued: deque[tuple[int, str]] = deque()  # from other threads (appended there)
        self._tick_texts: list[tuple[int, str]] = []  # this tick's: taken at its start + the loop's own
        self._loop_thread: int | None = None

    def tap(self, send: Callable[[object], None]) -> Callable[[object], None]:
        """``send`` that also takes every STATUSTEXT for the log channel."""
        def send_and_log(msg) -> None:
            if msg.get_msgId() == MAVLINK_MSG_ID_STATUSTEXT:
                text = msg.text.decode(errors="replace") if isinstance(msg.text, bytes) else msg.text
                entry = (int(msg.severity), text.rstrip("\0"))
                (self._tick_texts if threading.get_ident() == self._loop_thread else self._queued).append(entry)
            send(msg)
        return send_and_log

    def start_tick(self) -> None:
        """The loop, first in every tick: this thread is the loop's; what others queued is this tick's."""
        self._loop_thread = threading.get_ident()
        while self._queued:
            self._tick_texts.append(self._queued.popleft())

    def record(self, sim_ns: int, wall_ns: int, own_msg, point_ned: tuple[float, float] | None) -> None:
        """The tick's STATUSTEXTs; at VIZ_RATE_HZ of sim time the fix, the transform and the scene
        of the own state the tick used (``own_msg``: a usv.v1.VesselState or None), with
        ``point_ned`` the point its control point is driven to (None: no target)."""
        viz = self.viz
        for severity, text in self._tick_texts:
            self._emit("log", viz.log(sim_ns, severity, text), sim_ns, wall_ns)
        self._tick_texts.clear()
        if own_msg is None or not viz.due(sim_ns):
            return
        fix, tf = viz.pose(sim_ns, own_msg.lat_deg, own_msg.lon_deg, own_msg.x_n_m, own_msg.y_e_m, own_msg.psi_rad,
                           own_msg.u_ms, own_msg.v_ms)
        self._emit("fix", fix, sim_ns, wall_ns)
        self._emit("tf", tf, sim_ns, wall_ns)
        self._emit("scene", viz.setpoint(sim_ns, point_ned), sim_ns, wall_ns)

    def _emit(self, suffix: str, msg, sim_ns: int, wall_ns: int) -> None:
        data = msg.SerializeToString()
        topic_name = self.viz.topics[suffix]
        self.write(topic_name, msg, sim_ns, wall_ns, data)
        if self.publish is not None:
            self.publish(topic_name, data, msg.DESCRIPTOR.full_name)
