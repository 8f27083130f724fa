"""The plant's core, without transport: N hulls integrated together, commands held (ZOH), stale
commands zeroed, bad payloads rejected and counted. ``process/cli.py`` wraps it in a zenoh process;
tests drive it directly (injectable transport, STYLE.md 12).

Reads:  ActuatorCommand payloads of ``usv/<id>/cmd`` (``submit``). Order: within one sender
        epoch (``ActuatorCommand.epoch``, a per-process start id) and while the vessel's command is
        live, seq must increase (else ``out_of_order``); a new epoch (a restarted autopilot) is
        taken at once, and a stale vessel (no command for cmd_timeout_s) takes any seq, so neither a
        restart nor a forged seq = 2**64 - 1 locks a vessel out for longer than cmd_timeout_s.
Writes: VesselState per vessel (``state_messages``), EnvironmentLoads, applied commands
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass

import numpy as np
from google.protobuf.message import DecodeError

from autopilot.geodesy import GeoOrigin
from autopilot.msgs import SCHEMA_VERSION, ActuatorCommand, CommandMode, EnvironmentLoads, VesselState

from sitl_plant.physics.actuators import Thrusters
from sitl_plant.physics.hull import hull_step
from sitl_plant.physics.sensing import OwnStateSensor
from sitl_plant.process.plant_messages import PlantMessages, fill_states
from sitl_plant.scenario import Scenario

# Beyond these a command is a bug, not a thrust: rejected as out of range (the printed law of the
# paper peaks near 1e7 N and 1e11 N.m, which still passes).
MAX_ABS_TAU_U_N = 1e9
MAX_ABS_TAU_R_NM = 1e13

REJECT_REASONS = ("wrong_type", "parse", "schema_version", "wrong_id", "unknown_vessel", "non_finite", "out_of_range",
                  "out_of_order")


@dataclass(frozen=True)
class PlantSettings:
    state_rate_hz: float
    cmd_timeout_s: float
    lockstep_timeout_s: float
    origin: GeoOrigin

    @classmethod
    def from_scenario(cls, scn: Scenario) -> "PlantSettings":
        p = scn.plant
        return cls(p["state_rate_hz"], p["cmd_timeout_s"], p["lockstep_timeout_s"],
                   GeoOrigin(p["origin_lat_deg"], p["origin_lon_deg"]))

    @property
    def cmd_timeout_ns(self) -> int:
        return int(round(self.cmd_timeout_s * 1e9))


class PlantCore:
    """Size: the plant's whole state — held commands and their checks, the hulls, the impairment
    models between them, the messages out — in one object, so tests drive it without transport."""

    def __init__(self, scn: Scenario, settings: PlantSettings) -> None:
        self.scn = scn
        self.settings = settings
        self.h_s = scn.physics_step_s
        self.h_ns = int(round(self.h_s * 1e9))
        every = (1.0 / settings.state_rate_hz) / self.h_s
        if abs(every - round(every)) > 1e-6 or round(every) < 1:
            raise ValueError(f"plant.state_rate_hz: 1/{settings.state_rate_hz:g} s must be a whole multiple "
                             f"of physics.step_s = {self.h_s:g} s")
        self.state_every = int(round(every))
        self.ids = [f.vessel_id for f in scn.followers]
        self.index = {vid: i for i, vid in enumerate(self.ids)}
        self.kinematic_ids = [scn.leader_id]
        # lockstep acknowledgements of the relays of kinematic vessels (no thrust): id -> state tick
        self.ack: dict[int, int] = {vid: -1 for vid in self.kinematic_ids}
        n = len(self.ids)
        # Fortran order, as the batch engine's: each state column contiguous for eq. (1) and the
        # wave kernel's position reads over a large fleet (same arithmetic, same bits)
        self.x = np.asfortranarray([f.initial.as_tuple() for f in scn.followers], dtype=float)
        self.tau = np.zeros((n, 2))  # applied (held) command
        self.cmd_stamp_ns = np.full(n, -1, dtype=np.int64)  # sim time the held command was accepted
        self.cmd_seq = [-1] * n
        self.cmd_epoch = [0] * n  # the epoch (sender's start id) of the held command
        self.new_epochs = 0  # commands taken from a new sender epoch (a restarted autopilot)
        self.cmd_state_tick = [-1] * n
        self.stale = [True] * n  # no command yet: zero thrust
        self.loads = scn.loads()
        self.w = self.loads(0.0, self.x)
        # [impairments]: the same models, seeds and draw order as the in-process simulator
        self.sensor = OwnStateSensor(scn.impairments.own_state, n, self.h_s)
        self.sensor.record(self.x)
        self.thrusters = Thrusters(scn.impairments.thrusters, n, self.h_s)
        self.tick = 0
        self.rejected: Counter = Counter()
        self.stale_events = 0
        self.seq = 0
        self.msgs = PlantMessages(self.kinematic_ids, self.ids)

    @property
    def t_ns(self) -> int:
        return self.tick * self.h_ns

    @property
    def t_s(self) -> float:
        return self.tick * self.h_s

    # --- commands ------------------------------------------------------------------------
    def submit(self, key_vessel_id: int | None, payload: bytes | None) -> str | None:
        """Validate and hold one command (None: the sample's typed envelope was not an
        ActuatorCommand); returns the reject reason, or None if accepted."""
        reason = "wrong_type" if payload is None else self._validate(key_vessel_id, payload)
        if reason is not None:
            self.rejected[reason] += 1
        return reason

    def _validate(self, key_id, payload):
        try:
            cmd = ActuatorCommand.FromString(bytes(payload))
        except (DecodeError, ValueError, TypeError):
            return "parse"
        if cmd.schema_version != SCHEMA_VERSION:
            return "schema_version"
        if key_id is None or cmd.vessel_id != key_id:
            return "wrong_id"
        if cmd.vessel_id in self.ack:
            # a relay acknowledging a state tick (lockstep); it moves nothing, so no order is
            # enforced: a restarted relay is answered at once
            self.ack[cmd.vessel_id] = cmd.state_tick
            return None
        i = self.index.get(cmd.vessel_id)
        if i is None:
            return "unknown_vessel"
        if not (math.isfinite(cmd.tau_u_n) and math.isfinite(cmd.tau_r_nm)):
            return "non_finite"
        if abs(cmd.tau_u_n) > MAX_ABS_TAU_U_N or abs(cmd.tau_r_nm) > MAX_ABS_TAU_R_NM:
            return "out_of_range"
        if cmd.epoch == self.cmd_epoch[i] and not self.stale[i]:
            if cmd.seq <= self.cmd_seq[i]:
                return "out_of_order"
        elif cmd.epoch != self.cmd_epoch[i]:
            self.new_epochs += 1  # a restarted autopilot: its own order starts again
        self.cmd_seq[i], self.cmd_epoch[i] = cmd.seq, cmd.epoch
        self.cmd_state_tick[i] = cmd.state_tick
        stop = cmd.mode == CommandMode.COMMAND_MODE_STOP
        self.tau[i, 0] = 0.0 if stop else cmd.tau_u_n
        self.tau[i, 1] = 0.0 if stop else cmd.tau_r_nm
        self.cmd_stamp_ns[i] = self.t_ns
        self.stale[i] = False
        return None

    def answered(self, vessel_id: int, tick: int) -> bool:
        """Has this vessel's autopilot (or a kinematic vessel's relay) answered state tick ``tick``?"""
        if vessel_id in self.ack:
            return self.ack[vessel_id] == tick
        i = self.index.get(vessel_id)
        return i is not None and self.cmd_state_tick[i] == tick

    def apply_timeouts(self) -> list[int]:
        """Zero every command older than cmd_timeout; returns the ids that just went stale."""
        newly = []
        oldest_ok = self.t_ns - self.settings.cmd_timeout_ns  # an accepted stamp before this is stale
        for i, vid in enumerate(self.ids):
            if not self.stale[i] and self.cmd_stamp_ns[i] < oldest_ok:
                self.stale[i] = True
                self.tau[i] = 0.0
                self.stale_events += 1
                newly.append(vid)
        return newly

    # --- physics -------------------------------------------------------------------------
    def step(self) -> None:
        """One RK4 step of every hull with the held commands; loads evaluated inside RK4 (waves and
        wind at their own rate, linear between knots: physics/environment/sampling.py)."""
        tau = self.thrusters.step(self.tau)  # through the thrusters' lag and slew (identity when off)
        # the first stage's loads: self.w, this state's, evaluated for the record
        self.x = hull_step(self.x, tau, self.loads, self.scn.hull, self.t_s, self.h_s, w0=self.w)
        self.tick += 1
        self.sensor.record(self.x)
        self.w = self.loads(self.t_s, self.x)

    def is_state_tick(self) -> bool:
        return self.tick % self.state_every == 0

    # --- messages ------------------------------------------------------------------------
    def state_messages(self, publish: bool = True) -> list[VesselState]:
        """States of every vessel now; ``publish`` counts a publication (seq + 1). The messages
        are the plant's own, refilled by the next call (plant_messages.py)."""
        if publish:
            self.seq += 1
        origin, t_ns, states = self.settings.origin, self.t_ns, self.msgs.states
        lead = [self.scn.leader_path.state(self.t_s)] * len(self.kinematic_ids)
        return (fill_states(states, self.kinematic_ids, t_ns, self.seq, self.tick, lead, origin, True)
                + fill_states(states, self.ids, t_ns, self.seq, self.tick, self.x.tolist(), origin, False))

    def measured_messages(self, states: list[VesselState]) -> list[VesselState]:
        """What the autopilots are told: ``states`` (the truth, from state_messages) with every
        follower's replaced by the own-state sensor's measurement now; the truth itself when
        [impairments.own_state] is off. Call once per published state tick."""
        if not self.scn.impairments.own_state.enabled:
            return states
        meas = fill_states(self.msgs.measured, self.ids, self.t_ns, self.seq, self.tick,
                           self.sensor.measure(self.t_s).tolist(), self.settings.origin, False)
        by_id = dict(zip(self.ids, meas))
        return [m if m.kinematic else by_id[m.vessel_id] for m in states]

    def applied_messages(self) -> list[ActuatorCommand]:
        """The thrust the hulls get: the held command, or with [impairments.thrusters] the
        thrusters' output over the last step."""
        applied = self.thrusters.applied if self.scn.impairments.thrusters.enabled else self.tau
        return self.msgs.commands(self.t_ns, applied, self.cmd_seq, self.cmd_state_tick, self.stale)

    def held_messages(self) -> list[ActuatorCommand]:
        """The held commands (before the thrusters), for the log when [impairments.thrusters] is on."""
        return self.msgs.commands(self.t_ns, self.tau, self.cmd_seq, self.cmd_state_tick, None)

    def load_messages(self) -> list[EnvironmentLoads]:
        return self.msgs.loads(self.t_ns, self.w)
