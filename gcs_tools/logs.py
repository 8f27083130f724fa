"""Read a SITL run's MCAP logs back: per-follower series from the autopilots' logs, and the
metrics / figures of ``usv-sim run`` computed from them (same metrics.json schema).

Logs of killed processes are read too (mcap_files.py: no index needed, a torn tail dropped;
``FollowerLog.complete`` is False), and a vessel whose autopilot restarted has one file per
start (``autopilot-<sysid>-r<N>.mcap``): its series are the files joined in start order, its
parameters the last file's, its counters summed over the files."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from gcs_tools.mcap_files import McapLog, autopilot_files


@dataclass
class FollowerLog:
    sysid: int
    role: str
    t_s: np.ndarray  # sim time of each loop tick
    dist_m: np.ndarray
    angle_rad: np.ndarray
    state: np.ndarray  # (K, 6) own state used
    tau: np.ndarray  # (K, 2) command after limits
    target: np.ndarray  # (K, 6) tracked target (leader estimate), NaN when none
    mode: np.ndarray
    lateness_ms: np.ndarray
    compute_ms: np.ndarray
    failsafe: np.ndarray
    params: dict = field(default_factory=dict)
    counters: dict = field(default_factory=dict)
    complete: bool = True  # every file ended with its footer (False: a process was killed)
    files: int = 1  # process starts joined in this log
    state_age_s: np.ndarray | None = None  # age of the own state each tick used (None: not read)
    rate_hz: float = 50.0  # the loop's rate (config metadata): a tick is 1 / rate_hz of loop time

    def failsafe_s(self) -> float:
        """Loop time (ticks / rate_hz) in the leader-lost fail-safe."""
        return float(np.count_nonzero(self.failsafe)) / self.rate_hz

    def state_stale_s(self) -> float:
        """Loop time (ticks / rate_hz) on an own state older than FS_STATE_TMO_S: zero command
        (process.py), as the loop judged it when it ran."""
        if self.state_age_s is None:
            return 0.0
        tmo_s = float(self.params.get("FS_STATE_TMO_S", "nan"))
        return float(np.count_nonzero(self.state_age_s > tmo_s)) / self.rate_hz

    @property
    def measured(self) -> np.ndarray:
        """Ticks that measure the formation: a finite distance from an own state newer than the
        previous tick's. A tick on the same state (the plant stopped at the end of the run and
        the loop ticked on until its SIGINT, or the plant stalled) pairs a frozen hull with a
        leader estimate that moved on: its error is the staleness, not the formation's."""
        fresh = np.r_[True, np.diff(self.t_s) > 0] if len(self.t_s) else np.zeros(0, bool)
        return np.isfinite(self.dist_m) & fresh

    @property
    def geometry(self):
        from autopilot.control import Geometry

        return Geometry(float(self.params.get("FORM_DIST_M", "nan")), math.radians(float(self.params.get("FORM_ANG_DEG", "nan"))))


def _rows(path: Path) -> tuple[list, McapLog]:
    """One [status, state_in or None, target or None] per loop tick, in write order."""
    from autopilot.msgs import ControllerStatus, VesselState

    rows = []
    log = McapLog(path)
    for _, topic, m in log.messages():
        if topic.endswith("/status"):
            rows.append([ControllerStatus.FromString(m.data), None, None])
        elif topic.endswith("/state_in") and rows:
            rows[-1][1] = VesselState.FromString(m.data)
        elif topic.endswith("/target") and rows:
            rows[-1][2] = VesselState.FromString(m.data)
    return [r_ for r_ in rows if r_[1] is not None], log


def _summed(counters: list[dict]) -> dict:
    out: dict = {}
    for c in counters:
        for k, v in c.items():
            try:
                out[k] = out.get(k, 0) + int(float(v))
            except ValueError:
                out[k] = v
    return out


def read_autopilot_log(*paths: str | Path) -> FollowerLog:
    """One vessel's log: one file, or the files of its process starts in start order."""
    rows, logs = [], []
    for p in paths:
        r, lg = _rows(Path(p))
        rows += r
        logs.append(lg)
    meta = {k: v for lg in logs for k, v in lg.metadata.items()}  # the last start's params
    sysid = int(meta.get("config", {}).get("sysid", 0))
    st = [r_[0] for r_ in rows]
    states = [r_[1] for r_ in rows]
    nan6 = [math.nan] * 6

    def vec(v):
        return [v.x_n_m, v.y_e_m, v.psi_rad, v.u_ms, v.v_ms, v.r_rads]

    return FollowerLog(
        sysid=sysid, role=meta.get("config", {}).get("role", "?"),
        t_s=np.array([s.stamp_ns * 1e-9 for s in states]),
        dist_m=np.array([s.dist_m for s in st]), angle_rad=np.array([s.angle_rad for s in st]),
        state=np.array([vec(s) for s in states]).reshape(-1, 6),
        tau=np.array([[s.tau_u_n, s.tau_r_nm] for s in st]).reshape(-1, 2),
        target=np.array([vec(r_[2]) if r_[2] is not None else nan6 for r_ in rows]).reshape(-1, 6),
        mode=np.array([s.mode for s in st]), lateness_ms=np.array([s.lateness_ns * 1e-6 for s in st]),
        compute_ms=np.array([s.compute_ns * 1e-6 for s in st]),
        failsafe=np.array([s.failsafe for s in st]),
        params=meta.get("params", {}), counters=_summed([lg.metadata.get("counters", {}) for lg in logs]),
        complete=all(lg.complete for lg in logs), files=len(logs),
        state_age_s=np.array([s.state_age_ns * 1e-9 for s in st]),
        rate_hz=float(meta.get("config", {}).get("rate_hz", 50.0)),
    )


def follower_logs(log_dir: str | Path) -> list[FollowerLog]:
    out = []
    for paths in autopilot_files(log_dir).values():
        lg = read_autopilot_log(*paths)
        if lg.role in ("follower", "leader") and len(lg.t_s):
            out.append(lg)
    return out


def metrics_from_logs(log_dir: str | Path, scenario: str = "sitl") -> tuple[dict, object, object]:
    """metrics.json for a SITL run, plus a (result, scenario)-like pair for the figures."""
    from sitl_plant.metrics import vessel_metrics

    logs = [lg for lg in follower_logs(log_dir) if lg.role == "follower"]
    if not logs:
        raise FileNotFoundError(f"{log_dir}: no follower autopilot-*.mcap with data")
    out = {"scenario": scenario, "controller": "autopilot (practical preset unless changed)", "stable": True,
           "vessels": {}, "loop": {}}
    for lg in logs:
        ok = lg.measured
        g = lg.geometry
        if not ok.any():
            continue
        out["vessels"][str(lg.sysid)] = vessel_metrics(lg.t_s[ok], lg.dist_m[ok], lg.angle_rad[ok], g.dist_m, g.angle_rad,
                                                       lg.state[ok], lg.tau[ok])
        lat = lg.lateness_ms[10:] if len(lg.lateness_ms) > 20 else lg.lateness_ms
        out["loop"][str(lg.sysid)] = {
            "ticks": int(len(lg.t_s)), "overruns": int(float(lg.counters.get("overruns", 0))),
            "lateness_p50_ms": float(np.median(lat)), "lateness_p99_ms": float(np.percentile(lat, 99)),
            "lateness_max_ms": float(np.max(lat)), "compute_p99_ms": float(np.percentile(lg.compute_ms, 99)),
            "process_starts": lg.files, "log_complete": lg.complete,  # False: killed, counters partial
            "failsafe_s": lg.failsafe_s(), "state_stale_s": lg.state_stale_s(),  # loop time, ticks / rate_hz
        }
        if not np.all(np.isfinite(lg.state)):
            out["stable"] = False
    # align every follower on the first one's tick times for the figures
    t = logs[0].t_s
    def interp(lg, arr):
        return np.column_stack([np.interp(t, lg.t_s, arr[:, j]) for j in range(arr.shape[1])])
    state = np.stack([interp(lg, lg.state) for lg in logs], axis=1)
    tau = np.stack([interp(lg, lg.tau) for lg in logs], axis=1)
    tgt = logs[0].target
    res = SimpleNamespace(
        t_s=t, leader=tgt, follower_ids=[lg.sysid for lg in logs], state=state, tau=tau,
        status={"dist_m": np.stack([np.interp(t, lg.t_s, lg.dist_m) for lg in logs], axis=1),
                "angle_rad": np.stack([np.interp(t, lg.t_s, np.unwrap(lg.angle_rad)) for lg in logs], axis=1)},
    )
    scn = SimpleNamespace(name=scenario, leader_id=int(float(logs[0].params.get("FOLL_SYSID", 1))),
                          followers=[SimpleNamespace(vessel_id=lg.sysid, geometry=lg.geometry) for lg in logs])
    return out, res, scn


def plant_line(log_dir: str | Path) -> str | None:
    """One line on how the plant ran, from its MCAP's index: the pace it kept (sim time of its
    ticks over the wall time its log spans) against the pace asked, and its counters (overruns,
    commands zeroed as stale, states put late, lockstep timeouts). None without a plant log."""
    from mcap.reader import make_reader

    path = Path(log_dir) / "plant.mcap"
    if not path.exists():
        return None
    try:
        with open(path, "rb") as f:
            reader = make_reader(f)
            stats = reader.get_summary().statistics
            meta = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
        c, scn = meta["counters"], meta["scenario"]
        wall_s = (stats.message_end_time - stats.message_start_time) * 1e-9
        sim_s = int(c["ticks"]) * float(scn["physics_step_s"])
    except Exception as exc:  # noqa: BLE001 - a killed plant's log has no index (mcap_files.py reads it linearly)
        return f"plant: counters not read ({type(exc).__name__}: its log has no index, or no counters: killed?)"
    asked = "lockstep" if scn["pacing"] == "lockstep" else f"real time, {float(scn['speedup']):g}x asked"
    return (f"plant: {sim_s:.1f} s of sim time at {sim_s / wall_s if wall_s > 0 else math.nan:.2f}x real time "
            f"({asked}); {c['overruns']} overruns, {c['stale_events']} commands zeroed as stale, "
            f"{c.get('states_late', '0')} states put late, {c['lockstep_timeouts']} lockstep timeouts")


# Fields that depend on the wall clock or on the machine's speed, not on the simulation, or
# (epoch: a random id per process start) on nothing the simulation does.
WALL_CLOCK_FIELDS = ("compute_ns", "wall_ns", "lateness_ns", "waited_ns", "epoch")


def content_digest(log_dir: str | Path) -> dict[tuple[str, str], tuple[str, int]]:
    """(file, topic) -> (sha256 of every message's data and publish_time, message count), with the
    wall-clock fields of ControllerStatus and PlantTick and the epoch of ActuatorCommand zeroed.
    Two lockstep runs of one scenario give the same digest; so does a change that must not alter
    behaviour."""
    import hashlib

    from autopilot.msgs import ActuatorCommand, ControllerStatus, PlantTick

    typed = {"usv.v1.ControllerStatus": ControllerStatus, "usv.v1.PlantTick": PlantTick,
             "usv.v1.ActuatorCommand": ActuatorCommand}
    out = {}
    for p in sorted(Path(log_dir).glob("*.mcap")):
        acc: dict[str, list] = {}
        for schema, topic, m in McapLog(p).messages():
            data = m.data
            cls = typed.get(schema)
            if cls is not None:
                msg = cls.FromString(data)
                for name in WALL_CLOCK_FIELDS:
                    if name in cls.DESCRIPTOR.fields_by_name:
                        setattr(msg, name, 0)
                data = msg.SerializeToString()
            h = acc.setdefault(topic, [hashlib.sha256(), 0])
            h[0].update(data)
            h[0].update(m.publish_time.to_bytes(8, "little", signed=True))
            h[1] += 1
        out.update({(p.name, t): (h.hexdigest(), n) for t, (h, n) in acc.items()})
    return out
