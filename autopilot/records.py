"""The messages one loop tick produces, built from what the loop knows: the ActuatorCommand
(zenoh + MCAP), the ControllerStatus with the loop timing (zenoh + MCAP), the tracked target
(MCAP) and the vehicle's telemetry snapshot (MAVLink streams). Pure builders, no I/O.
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


def new_epoch() -> int:
    """This process start's id for its commands (ActuatorCommand.epoch): random, never 0."""
    return int.from_bytes(os.urandom(8), "little") | 1


def command_message(sysid: int, stamp_ns: int, seq: int, state_tick: int, tau_u_n: float, tau_r_nm: float,
                    mode: CommandMode, *, epoch: int) -> ActuatorCommand:
    return ActuatorCommand(schema_version=SCHEMA_VERSION, vessel_id=sysid, stamp_ns=stamp_ns, seq=seq,
                           state_tick=state_tick, tau_u_n=tau_u_n, tau_r_nm=tau_r_nm, mode=mode, epoch=epoch)


def stop_message(sysid: int, seq: int, *, epoch: int) -> ActuatorCommand:
    """Zero thrust and torque: what a failed tick sends."""
    return ActuatorCommand(schema_version=SCHEMA_VERSION, vessel_id=sysid, seq=seq, mode=CommandMode.COMMAND_MODE_STOP,
                           epoch=epoch)


def status_message(*, sysid: int, stamp_ns: int, seq: int, tick, st, tau_u_n: float, tau_r_nm: float,
                   compute_ns: int, leader_age_s: float, state_age_s: float, mode: int, failsafe: bool,
                   overruns: int) -> ControllerStatus:
    """``tick`` is the pacing's Tick; ``st`` the controller's status record, or None when it did not run."""
    m = ControllerStatus(schema_version=SCHEMA_VERSION, vessel_id=sysid, stamp_ns=stamp_ns, seq=seq,
                         tau_u_n=tau_u_n, tau_r_nm=tau_r_nm, tick=tick.index, deadline_ns=tick.deadline_ns,
                         lateness_ns=tick.lateness_ns, compute_ns=compute_ns, leader_age_ns=_age_ns(leader_age_s),
                         state_age_ns=_age_ns(state_age_s))
    for f in STATUS_COPY:
        setattr(m, f, math.nan if st is None else float(getattr(st, f)))
    if st is not None:
        m.sat_u, m.sat_r, m.fault = bool(st.sat_u), bool(st.sat_r), bool(st.fault)
    m.mode, m.failsafe, m.overruns = mode, failsafe, overruns
    return m


def target_message(vessel_id: int, stamp_ns: int, seq: int, state_tick: int, target: VesselState) -> VesselStateMsg:
    """What the controller tracked (leader estimate, hold point or path point), as a kinematic state."""
    return VesselStateMsg(schema_version=SCHEMA_VERSION, vessel_id=vessel_id, stamp_ns=stamp_ns, seq=seq,
                          tick=state_tick, x_n_m=target.x_m, y_e_m=target.y_m, psi_rad=target.psi_rad,
                          u_ms=target.u_ms, v_ms=target.v_ms, r_rads=target.r_rads, kinematic=True)


def telemetry(own: VesselStateMsg | None, boot_ms: int, failsafe: bool) -> Telemetry:
    if own is None:
        return Telemetry(boot_ms, failsafe=failsafe)
    return Telemetry(boot_ms, own.lat_deg, own.lon_deg, own.x_n_m, own.y_e_m, own.psi_rad, own.u_ms, own.v_ms,
                     own.r_rads, failsafe=failsafe)
