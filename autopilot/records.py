"""The messages one loop tick produces, built from what the loop knows: the ActuatorCommand
(zenoh + MCAP), the ControllerStatus with the loop timing (zenoh + MCAP), the tracked target
(MCAP) and the vehicle's telemetry snapshot (MAVLink streams). Pure builders, no I/O.

The per-tick builders fill the message given as ``out`` (the loop keeps one of each: no schema
object allocated per tick) and set every field each time, so a reused message carries nothing
over from the tick before; without ``out`` they return a new one.
"""

from __future__ import annotations

import math
import os

from autopilot.control import VesselState
from autopilot.mavlink_vehicle import Telemetry
from autopilot.msgs import SCHEMA_VERSION, ActuatorCommand, CommandMode, ControllerStatus
from autopilot.msgs import VesselState as VesselStateMsg

# ControllerStatus fields copied from the controller's status record (NaN when it did not run)
STATUS_COPY = ("e_x_m", "e_y_m", "e_psi_rad", "dist_m", "angle_rad", "v_x", "v_y", "v_psi", "gamma_u_ms",
               "gamma_v_ms", "gamma_r_rads", "s_surge", "s_yaw", "r_ref_rads", "tau_u_unsat_n", "tau_r_unsat_nm")


def _age_ns(age_s: float) -> int:
    """Data age for the log: ns, capped at 1e9 s; -1 when there never was any data."""
    return int(min(age_s, 1e9) * 1e9) if math.isfinite(age_s) else -1


def tick_topics(sysid: int) -> dict[str, str]:
    """The loop's MCAP topic names (filled messages, ``out``, are recorded under these), formatted once."""
    return {k: f"usv/{sysid}/{k}" for k in ("status", "cmd", "state_in", "target")}


def new_epoch() -> int:
    """This process start's id for its commands (ActuatorCommand.epoch): random, never 0."""
    return int.from_bytes(os.urandom(8), "little") | 1


def command_message(sysid: int, stamp_ns: int, seq: int, state_tick: int, tau_u_n: float, tau_r_nm: float,
                    mode: CommandMode, *, epoch: int, out: ActuatorCommand | None = None) -> ActuatorCommand:
    m = ActuatorCommand() if out is None else out
    m.schema_version, m.vessel_id, m.stamp_ns, m.seq, m.state_tick = SCHEMA_VERSION, sysid, stamp_ns, seq, state_tick
    m.tau_u_n, m.tau_r_nm, m.mode, m.epoch = tau_u_n, tau_r_nm, mode, epoch
    return m


def stop_message(sysid: int, seq: int, *, epoch: int) -> ActuatorCommand:
    """Zero thrust and torque: what a failed tick sends."""
    return ActuatorCommand(schema_version=SCHEMA_VERSION, vessel_id=sysid, seq=seq, mode=CommandMode.COMMAND_MODE_STOP,
                           epoch=epoch)


def status_message(*, sysid: int, stamp_ns: int, seq: int, tick, st, tau_u_n: float, tau_r_nm: float,
                   compute_ns: int, leader_age_s: float, state_age_s: float, mode: int, failsafe: bool,
                   overruns: int, out: ControllerStatus | None = None) -> ControllerStatus:
    """``tick`` is the pacing's Tick; ``st`` the controller's status record, or None when it did not run."""
    m = ControllerStatus() if out is None else out
    m.schema_version, m.vessel_id, m.stamp_ns, m.seq, m.tau_u_n, m.tau_r_nm = (SCHEMA_VERSION, sysid, stamp_ns, seq,
                                                                               tau_u_n, tau_r_nm)
    m.tick, m.deadline_ns, m.lateness_ns, m.compute_ns = tick.index, tick.deadline_ns, tick.lateness_ns, compute_ns
    m.leader_age_ns, m.state_age_ns = _age_ns(leader_age_s), _age_ns(state_age_s)
    for f in STATUS_COPY:
        setattr(m, f, math.nan if st is None else float(getattr(st, f)))
    if st is not None:
        m.sat_u, m.sat_r, m.fault = bool(st.sat_u), bool(st.sat_r), bool(st.fault)
    else:
        m.sat_u = m.sat_r = m.fault = False
    m.mode, m.failsafe, m.overruns = mode, failsafe, overruns
    return m


def target_message(vessel_id: int, stamp_ns: int, seq: int, state_tick: int, target: VesselState,
                   out: VesselStateMsg | None = None) -> VesselStateMsg:
    """What the controller tracked (leader estimate, hold point or path point), as a kinematic state."""
    m = VesselStateMsg() if out is None else out
    m.schema_version, m.vessel_id, m.stamp_ns, m.seq, m.tick = SCHEMA_VERSION, vessel_id, stamp_ns, seq, state_tick
    m.x_n_m, m.y_e_m, m.psi_rad, m.u_ms, m.v_ms, m.r_rads = (target.x_m, target.y_m, target.psi_rad, target.u_ms,
                                                             target.v_ms, target.r_rads)
    m.kinematic = True
    return m


def telemetry(own: VesselStateMsg | None, boot_ms: int, failsafe: bool) -> Telemetry:
    if own is None:
        return Telemetry(boot_ms, failsafe=failsafe)
    return Telemetry(boot_ms, own.lat_deg, own.lon_deg, own.x_n_m, own.y_e_m, own.psi_rad, own.u_ms, own.v_ms,
                     own.r_rads, failsafe=failsafe)
