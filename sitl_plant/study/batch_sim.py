"""Many runs of one scenario at once: ``simulate_batch`` integrates R runs that share their
structure (same scenario, leader, rates, loads, controller branches) and differ in the follower
poses and slots, in any numeric controller row (a parameter grid) and in the [verdict] bounds, as
one numpy state array of L = R x N lanes (N followers per run; lane r N + i is follower i of run r).

The time line of each tick is simulator.py's, step by step: leader at t_k, loads at t_k, the
divergence check (per run: a diverged run stops being recorded at that tick, exactly where its
one-run simulation stops; its lanes are zeroed so they trip no bound again), the controllers
(autopilot/control/batch.py: FormationController over lanes), the record, then the plant's
RK4 steps with the command held through the thrusters. Same functions, wider arrays: the results
equal ``simulate`` per run to the last bit but for the status field dist_m (tests/test_batch.py).

Impairments: the own-state sensor (physics/sensing.BatchOwnStateSensor: per-lane seeded
streams, drawn in blocks), the navigation filter (autopilot/navigation.BatchNavigator), thruster
lag and slew (physics/actuators.Thrusters, already vectorized) and model mismatch (per-lane
controller rows) are vectorized; the leader link keeps one scalar ``LeaderFeed`` per lane, fed
only on the ticks a message is sent or arrives, and extrapolates every lane's estimate at once
(study/onboard.py BatchLeaderFeeds). The sea loads (waves, wind, current) are vectorized over
vessels and give the same bits for 2 or 2000 rows (the wave kernel works per row: waves.py); at
their own rate (physics/environment/sampling.py) their knots come from the same calls of
rk4_step at the same times as in the one-run path, so they are the same knots. Nothing falls back today
(``fallback_reason``); study/batch_jobs.py still runs a job that writes files, or a group of
one, on the one-run path.
"""

from __future__ import annotations

import math

import numpy as np

from autopilot.control.batch import STATUS_FIELDS, BatchController, BatchParams
from autopilot.geodesy import GeoOrigin
from autopilot.navigation import BatchNavigator

from sitl_plant.physics.actuators import Thrusters
from sitl_plant.physics.environment import build_loads
from sitl_plant.physics.hull import hull_step
from sitl_plant.physics.sensing import BatchOwnStateSensor
from sitl_plant.scenario import Scenario
from sitl_plant.verdict import divergence

from .onboard import BatchLeaderFeeds, LeaderFeed
from .simulator import SimResult

# the status fields sitl_plant/metrics.py reads: a study records only these (memory: 8 B x K x L each)
METRIC_STATUS = ("dist_m", "angle_rad", "gamma_u_ms", "gamma_v_ms", "sat_u", "sat_r")


def fallback_reason(scn: Scenario) -> str | None:
    """Why this scenario must take the one-run path, None when the batch engine runs it. Every
    feature of simulator.py is vectorized today, so this is None; a model added to the one-run
    path before the batch engine learns it names itself here (batch_jobs.py then falls back)."""
    return None


PER_RUN_FOLLOWER_KEYS = ("x_m", "y_m", "psi_rad", "u_ms", "v_ms", "r_rads", "dist_m", "angle_rad")


def batch_key(scn: Scenario) -> str:
    """Runs with equal keys can share a batch: the resolved scenario without what may differ per
    run (follower poses and slots, numeric controller rows, [verdict], [impairments.model], seeds)."""
    import json

    from autopilot.control.batch import STRUCTURAL

    doc = {k: v for k, v in scn.raw.items() if k not in ("controller", "verdict", "preset")}
    doc["followers"] = [{k: v for k, v in f.items() if k not in PER_RUN_FOLLOWER_KEYS} for f in scn.raw["followers"]]
    # the sensing and link models' seeds: per run (each lane draws from its own run's seed)
    doc["impairments"] = {k: {f: x for f, x in v.items() if f != "seed"} if isinstance(v, dict) else v
                          for k, v in scn.raw.get("impairments", {}).items() if k != "model"}
    doc["structure"] = {k: int(getattr(scn.controller, k)) for k in STRUCTURAL + ("nav_enable",)}
    return json.dumps(doc, sort_keys=True, default=str)


def simulate_batch(scns: list[Scenario], status_fields: tuple[str, ...] | None = METRIC_STATUS) -> list[SimResult]:
    """One SimResult per scenario, as ``simulate(scn)`` gives it (status: only ``status_fields``;
    all of them, and the measured states, when None)."""
    run = _BatchRun(scns, status_fields)
    with np.errstate(all="ignore"):  # a diverging run overflows in its own lanes only
        for k in range(run.ticks):
            run.tick(k)
    return run.results()


class _BatchRun:
    def __init__(self, scns: list[Scenario], status_fields) -> None:
        ref = self.scn = scns[0]
        key = batch_key(ref)
        for s in scns:
            why = fallback_reason(s)
            if why:
                raise ValueError(f"batch: {why}")
            if batch_key(s) != key:
                raise ValueError(f"batch: {s.name} differs from {ref.name} in its structure (batch_key)")
        self.scns, self.r, n = scns, len(scns), len(ref.followers)
        self.n, lanes = n, len(scns) * n
        self.ctrl = BatchController(BatchParams([s.follower_controller() for s in scns for _ in s.followers]))
        self.geom = tuple(np.array([getattr(f.geometry, k) for s in scns for f in s.followers])
                          for k in ("dist_m", "angle_rad", "dist_rate_ms", "angle_rate_rads"))
        # Fortran order: each state column (x, y, psi, u, v, r over the lanes) is contiguous, so
        # hull_rhs and the controller's column reads run at memory speed (same arithmetic, same bits)
        self.x = np.asfortranarray([f.initial.as_tuple() for s in scns for f in s.followers], dtype=float)
        self.loads = build_loads(ref.environment_config(), ref.hull, ref.geometry, lanes)
        imp = ref.impairments
        self.sensor = None if not imp.own_state.enabled else BatchOwnStateSensor(
            imp.own_state, [s.impairments.own_state.seed for s in scns for _ in s.followers],
            [i for _ in scns for i in range(n)], ref.physics_step_s)
        if self.sensor is not None:
            self.sensor.record(self.x)
        self.nav = BatchNavigator.from_batch_params(self.ctrl.params)
        self.feeds = None if not imp.leader_link.enabled else BatchLeaderFeeds(_leader_feeds(scns, self.ctrl.params))
        self.thrusters = Thrusters(ref.impairments.thrusters, lanes, ref.physics_step_s)
        self.bounds = np.array([[s.verdict.diverge_speed_ms, s.verdict.diverge_yaw_rate_rads, s.verdict.diverge_range_m]
                                for s in scns for _ in s.followers])
        self.ticks = int(math.floor(ref.duration_s / ref.control_period_s + 1e-9)) + 1
        self.fields = STATUS_FIELDS if status_fields is None else tuple(status_fields)
        self._cols = [STATUS_FIELDS.index(f) for f in self.fields]
        k = self.ticks
        self.t_rec, self.lead_rec = np.full(k, np.nan), np.full((k, 6), np.nan)
        self.x_rec, self.tau_rec = np.full((k, lanes, 6), np.nan), np.full((k, lanes, 2), np.nan)
        self.w_rec, self.st_rec = np.full((k, lanes, 3), np.nan), np.full((k, len(self.fields), lanes), np.nan)
        self.meas_rec = np.full((k, lanes, 6), np.nan) if status_fields is None else None
        self.k_end = [self.ticks] * self.r
        self.failure: list[tuple[str, float] | None] = [None] * self.r

    def tick(self, k: int) -> None:
        scn, period = self.scn, self.scn.control_period_s
        t = k * period
        lead = scn.leader_path.state(t)
        w = self.loads(t, self.x)
        intact = self._check_divergence(k, t)  # False: lanes were zeroed, w is not their loads
        meas = self.x if self.sensor is None else self.sensor.measure(t)
        own = meas if self.nav is None else self.nav.update(period, meas)
        leader, active = (lead, None) if self.feeds is None else self.feeds.leader_at(t, lead)
        tau, status = self.ctrl.update(period, own, leader, self.geom, w, active)
        self.t_rec[k], self.lead_rec[k], self.x_rec[k] = t, lead, self.x
        if self.meas_rec is not None:
            self.meas_rec[k] = meas
        self.tau_rec[k], self.w_rec[k], self.st_rec[k] = tau, w, status[self._cols]
        if k < self.ticks - 1:
            self._integrate(t, tau, w if intact else None)

    def _check_divergence(self, k: int, t: float) -> bool:
        """simulator.py's divergence check per run; the fast path over every lane at once. False
        when a run diverged (its lanes are zeroed)."""
        a = np.abs(self.x)
        ok = (np.maximum(a[:, 3], a[:, 4]) <= self.bounds[:, 0]) & (a[:, 5] <= self.bounds[:, 1]) \
            & (np.maximum(a[:, 0], a[:, 1]) <= self.bounds[:, 2])
        if ok.all():
            return True
        for r in np.unique(np.nonzero(~ok)[0] // self.n):
            sl = slice(r * self.n, (r + 1) * self.n)
            if self.failure[r] is None:
                self.failure[r], self.k_end[r] = (divergence(self.x[sl], self.scns[r].verdict), t), k
            self.x[sl] = 0.0  # out of the study from here on; keeps its lanes off the slow path
        return False

    def _integrate(self, t: float, tau: np.ndarray, w: np.ndarray | None) -> None:
        """w: loads(t, x) of this state, the first stage's (simulator.py), or None to evaluate them."""
        h = self.scn.physics_step_s
        for j in range(self.scn.physics_per_tick):
            applied = self.thrusters.step(tau)
            self.x = hull_step(self.x, applied, self.loads, self.scn.hull, t + j * h, h, w0=w if j == 0 else None)
            if self.sensor is not None:
                self.sensor.record(self.x)

    def results(self) -> list[SimResult]:
        out = []
        for r, scn in enumerate(self.scns):
            k, sl = self.k_end[r], slice(r * self.n, (r + 1) * self.n)
            failure, t_fail = self.failure[r] if self.failure[r] else (None, None)
            status = {f: self.st_rec[:k, j, sl] for j, f in enumerate(self.fields)}
            out.append(SimResult(
                scenario=scn.name, t_s=self.t_rec[:k], leader=self.lead_rec[:k],
                follower_ids=[f.vessel_id for f in scn.followers], state=self.x_rec[:k, sl], tau=self.tau_rec[:k, sl],
                loads=self.w_rec[:k, sl], status=status, stable=failure is None, failure=failure,
                failure_time_s=t_fail, measured=None if self.meas_rec is None else self.meas_rec[:k, sl],
                meta={"control_rate_hz": scn.control_rate_hz, "physics_step_s": scn.physics_step_s,
                      "duration_s": scn.duration_s, "batch_runs": self.r,
                      "leader_delivered": [f.delivered for f in self.feeds.feeds[sl]] if self.feeds else [0] * self.n,
                      "leader_sent": [f.link.sent for f in self.feeds.feeds[sl]] if self.feeds else [0] * self.n}))
        return out


def _leader_feeds(scns: list[Scenario], params) -> list[LeaderFeed]:
    """One LeaderFeed per lane, as simulator.py builds them (per-run seed, follower index)."""
    ref = scns[0]
    origin = GeoOrigin(ref.plant["origin_lat_deg"], ref.plant["origin_lon_deg"])
    extrap = np.broadcast_to(params.lead_extrap_s, (params.n_lanes,))
    latency = np.broadcast_to(params.lead_latency_s, (params.n_lanes,))
    fade = np.broadcast_to(params.lead_fade_s, (params.n_lanes,))
    return [LeaderFeed(s.impairments.leader_link, i, origin, s.leader_path, float(extrap[j]), float(latency[j]),
                       float(fade[j]))
            for j, (s, i) in enumerate((s, i) for s in scns for i in range(len(s.followers)))]

