"""In-process simulation: the plant at its physics step, each follower's controller at its
control rate with the command held between ticks (zero-order hold).

These are the same objects the processes will run: ``FormationController`` per follower,
``hull_step`` (eq. (1), RK4) for all hulls at once, the scenario's loads and leader path.

Time line of one control tick k (t_k = k T):
  1. every controller reads its own state as measured at t_k (physics/sensing.py: the true state
     when [impairments.own_state] is off) and the leader as its autopilot would see it
     (study/onboard.py: the true leader when [impairments.leader_link] is off), returns a command;
  2. the plant integrates [t_k, t_k + T] in ``physics_per_tick`` RK4 steps with that command held,
     through the thrusters (physics/actuators.py: lag and slew, when enabled);
  3. the tick is recorded (true and measured state at t_k, command computed at t_k, loads at t_k).
The controllers use the scenario's hull coefficients, scaled by [impairments.model] when enabled.
A run stops early, as diverged, when a state becomes non-finite or leaves the scenario's
[verdict] diverge_* bounds (sitl_plant/verdict.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from autopilot.control import Command, Disturbance, FormationController, VesselState
from autopilot.control.controller import ControllerStatus
from autopilot.geodesy import GeoOrigin
from autopilot.navigation import Navigator

from sitl_plant.physics.actuators import Thrusters
from sitl_plant.physics.hull import hull_step
from sitl_plant.physics.sensing import OwnStateSensor
from sitl_plant.scenario import Scenario
from sitl_plant.verdict import divergence

from .onboard import LeaderFeed

STATUS_FIELDS = ControllerStatus.field_names()


@dataclass
class SimResult:
    scenario: str
    t_s: np.ndarray  # (K,)
    leader: np.ndarray  # (K, 6)
    follower_ids: list[int]
    state: np.ndarray  # (K, N, 6)
    tau: np.ndarray  # (K, N, 2) commanded (after limits)
    loads: np.ndarray  # (K, N, 3)
    status: dict[str, np.ndarray]  # field -> (K, N)
    stable: bool
    failure: str | None = None
    failure_time_s: float | None = None
    measured: np.ndarray | None = None  # (K, N, 6) the own states the controllers were given
    meta: dict = field(default_factory=dict)

    def save_npz(self, path) -> None:
        np.savez_compressed(
            path, t_s=self.t_s, leader=self.leader, follower_ids=np.array(self.follower_ids),
            state=self.state, tau=self.tau, loads=self.loads,
            **{f"status_{k}": v for k, v in self.status.items()},
        )


def simulate(scn: Scenario, progress=None) -> SimResult:
    run = _Run(scn)
    for k in range(run.ticks):
        if not run.tick(k):
            break
        if progress is not None and k % 500 == 0:
            progress(k / run.ticks)
    return run.result()


class _Run:
    """One closed-loop run: the hulls, the impairment models between them and the controllers
    (sensor -> controller -> thrusters -> hull), and the per-tick records."""

    def __init__(self, scn: Scenario) -> None:
        self.scn = scn
        n = self.n = len(scn.followers)
        imp = scn.impairments
        self.loads = scn.loads()
        params = scn.follower_controller()
        self.ctrls = [FormationController(params) for _ in scn.followers]
        self.navs = [Navigator.from_params(params) for _ in scn.followers]
        self.geoms = [f.geometry for f in scn.followers]
        self.x = np.array([f.initial.as_tuple() for f in scn.followers], dtype=float)
        self.sensor = OwnStateSensor(imp.own_state, n, scn.physics_step_s)
        self.sensor.record(self.x)
        self.thrusters = Thrusters(imp.thrusters, n, scn.physics_step_s)
        origin = GeoOrigin(scn.plant["origin_lat_deg"], scn.plant["origin_lon_deg"])
        self.feeds = [LeaderFeed(imp.leader_link, i, origin, scn.leader_path, params.lead_extrap_s, params.lead_latency_s,
                                 params.lead_fade_s)
                      for i in range(n)]
        self.ticks = int(math.floor(scn.duration_s / scn.control_period_s + 1e-9)) + 1
        self.t_rec = np.full(self.ticks, np.nan)
        self.lead_rec = np.full((self.ticks, 6), np.nan)
        self.x_rec = np.full((self.ticks, n, 6), np.nan)
        self.meas_rec = np.full((self.ticks, n, 6), np.nan)
        self.tau_rec = np.full((self.ticks, n, 2), np.nan)
        self.w_rec = np.full((self.ticks, n, 3), np.nan)
        self.st_rows: list[list] = []  # per tick, one ControllerStatus per follower; stacked at the end
        self.tau = np.zeros((n, 2))  # commanded, held (ZOH)
        self.failure: tuple[str, float] | None = None
        self.k_end = self.ticks

    def tick(self, k: int) -> bool:
        """Control tick k, then the physics to the next one; False when the run diverged."""
        scn, period = self.scn, self.scn.control_period_s
        t = k * period
        lead = scn.leader_path.state(t)
        truth = VesselState(*lead)
        w = self.loads(t, self.x)
        bad = divergence(self.x, scn.verdict)
        if bad:
            self.failure, self.k_end = (bad, t), k
            return False
        meas = self.sensor.measure(t)
        row = []
        ml, wl = meas.tolist(), w.tolist()
        for i, c in enumerate(self.ctrls):
            own = VesselState(*ml[i])
            own = own if self.navs[i] is None else self.navs[i].update(period, own)
            leader = self.feeds[i].leader_at(t, truth)
            if leader is None:  # no leader fix yet: zero command, as the autopilot's STOP
                cmd, st = Command(0.0, 0.0), c.idle_status()
            else:
                cmd, st = c.update(period, own, leader, self.geoms[i], Disturbance(*wl[i]))
            self.tau[i, 0], self.tau[i, 1] = cmd.tau_u_n, cmd.tau_r_nm
            row.append(st)
        self.st_rows.append(row)
        self.t_rec[k], self.lead_rec[k], self.x_rec[k], self.meas_rec[k] = t, lead, self.x, meas
        self.tau_rec[k], self.w_rec[k] = self.tau, w
        if k < self.ticks - 1:
            self._integrate(t, w)
        return True

    def _integrate(self, t: float, w: np.ndarray) -> None:
        """The physics steps to the next control tick; w = loads(t, x) of this state (the first
        stage's loads: not evaluated twice, as the plant's core.step)."""
        h = self.scn.physics_step_s
        for j in range(self.scn.physics_per_tick):
            applied = self.thrusters.step(self.tau)
            self.x = hull_step(self.x, applied, self.loads, self.scn.hull, t + j * h, h, w0=w if j == 0 else None)
            self.sensor.record(self.x)

    def result(self) -> SimResult:
        scn, n = self.scn, self.n
        sl = slice(0, self.k_end)
        st_arr = np.array(self.st_rows, dtype=float).reshape(len(self.st_rows), n, len(STATUS_FIELDS))
        failure, t_fail = self.failure if self.failure else (None, None)
        return SimResult(
            scenario=scn.name, t_s=self.t_rec[sl], leader=self.lead_rec[sl],
            follower_ids=[fs.vessel_id for fs in scn.followers], state=self.x_rec[sl], tau=self.tau_rec[sl],
            loads=self.w_rec[sl], status={name: st_arr[:, :, j] for j, name in enumerate(STATUS_FIELDS)},
            stable=self.failure is None, failure=failure, failure_time_s=t_fail, measured=self.meas_rec[sl],
            meta={"control_rate_hz": scn.control_rate_hz, "physics_step_s": scn.physics_step_s,
                  "duration_s": scn.duration_s, "leader_delivered": [f.delivered for f in self.feeds],
                  "leader_sent": [f.link.sent if f.link else 0 for f in self.feeds]},
        )


def predict_open_loop(scn: Scenario, tau_by_id: dict[int, tuple[float, float]], ticks: int) -> np.ndarray:
    """Follower states (ticks + 1, N, 6) under constant commands from t = 0, integrated with the
    same hull model, loads and physics step as ``simulate`` and the plant process."""
    hull, loads, h = scn.hull, scn.loads(), scn.physics_step_s
    x = np.array([f.initial.as_tuple() for f in scn.followers], dtype=float)
    tau = np.array([tau_by_id.get(f.vessel_id, (0.0, 0.0)) for f in scn.followers], dtype=float)
    out = np.empty((ticks + 1,) + x.shape)
    out[0] = x
    for k in range(ticks):
        x = hull_step(x, tau, loads, hull, k * h, h)
        out[k + 1] = x
    return out
