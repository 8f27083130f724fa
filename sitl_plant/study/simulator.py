"""In-process simulation: the plant at its physics step, each follower's controller at its
control rate with the command held between ticks (zero-order hold).

These are the same objects the processes will run: ``FormationController`` per follower,
``hull_rhs`` + ``rk4_step`` for all hulls at once, the scenario's loads and leader path.

Time line of one control tick k (t_k = k T):
  1. every controller reads its own hull state and the leader state at t_k, returns a command;
  2. the plant integrates [t_k, t_k + T] in ``physics_per_tick`` RK4 steps with that command held;
  3. the tick is recorded (state at t_k, command computed at t_k, loads at t_k).
A run stops early, as diverged, when a state becomes non-finite or leaves the scenario's
[verdict] diverge_* bounds (sitl_plant/verdict.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from autopilot.control import Disturbance, FormationController, VesselState
from autopilot.control.controller import ControllerStatus

from sitl_plant.physics.hull import hull_rhs, rk4_step
from sitl_plant.scenario import Scenario
from sitl_plant.verdict import divergence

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
    meta: dict = field(default_factory=dict)

    def save_npz(self, path) -> None:
        np.savez_compressed(
            path, t_s=self.t_s, leader=self.leader, follower_ids=np.array(self.follower_ids),
            state=self.state, tau=self.tau, loads=self.loads,
            **{f"status_{k}": v for k, v in self.status.items()},
        )


def simulate(scn: Scenario, progress=None) -> SimResult:
    n = len(scn.followers)
    hull = scn.hull
    loads = scn.loads()
    ctrls = [FormationController(scn.controller) for _ in scn.followers]
    geoms = [f.geometry for f in scn.followers]
    x = np.array([f.initial.as_tuple() for f in scn.followers], dtype=float)
    h, m, period = scn.physics_step_s, scn.physics_per_tick, scn.control_period_s
    ticks = int(math.floor(scn.duration_s / period + 1e-9)) + 1
    t_rec = np.full(ticks, np.nan)
    lead_rec = np.full((ticks, 6), np.nan)
    x_rec = np.full((ticks, n, 6), np.nan)
    tau_rec = np.full((ticks, n, 2), np.nan)
    w_rec = np.full((ticks, n, 3), np.nan)
    st_rows: list[list] = []  # per tick, one ControllerStatus per follower; stacked at the end
    tau = np.zeros((n, 2))

    def f(t, xs):
        return hull_rhs(xs, tau, loads(t, xs), hull)

    stable, failure, t_fail = True, None, None
    k_end = ticks
    for k in range(ticks):
        t = k * period
        lead = scn.leader_path.state(t)
        leader = VesselState(*lead)
        w = loads(t, x)
        bad = divergence(x, scn.verdict)
        if bad:
            stable, failure, t_fail, k_end = False, bad, t, k
            break
        row = []
        xl, wl = x.tolist(), w.tolist()
        for i, c in enumerate(ctrls):
            cmd, st = c.update(period, VesselState(*xl[i]), leader, geoms[i], Disturbance(*wl[i]))
            tau[i, 0], tau[i, 1] = cmd.tau_u_n, cmd.tau_r_nm
            row.append(st)
        st_rows.append(row)
        t_rec[k] = t
        lead_rec[k] = lead
        x_rec[k] = x
        tau_rec[k] = tau
        w_rec[k] = w
        if k == ticks - 1:
            break
        for j in range(m):
            x = rk4_step(f, t + j * h, x, h)
        if progress is not None and k % 500 == 0:
            progress(k / ticks)
    sl = slice(0, k_end if not stable else ticks)
    st_arr = np.array(st_rows, dtype=float).reshape(len(st_rows), n, len(STATUS_FIELDS))
    return SimResult(
        scenario=scn.name, t_s=t_rec[sl], leader=lead_rec[sl], follower_ids=[fs.vessel_id for fs in scn.followers],
        state=x_rec[sl], tau=tau_rec[sl], loads=w_rec[sl],
        status={name: st_arr[:, :, j] for j, name in enumerate(STATUS_FIELDS)}, stable=stable, failure=failure,
        failure_time_s=t_fail, meta={"control_rate_hz": scn.control_rate_hz, "physics_step_s": h,
                                     "duration_s": scn.duration_s},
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
        x = rk4_step(lambda t, xs: hull_rhs(xs, tau, loads(t, xs), hull), k * h, x, h)
        out[k + 1] = x
    return out
