"""An impaired run is the same run in the in-process simulator and in the real processes
(plant + virtual leader + two follower autopilots, lockstep over zenoh and MAVLink), and the
plant's log shows each impairment as configured (noise sigma, latency, thruster lag within 10 %)."""

import math
import signal

import numpy as np
import pytest
from mcap.reader import make_reader

from autopilot.msgs import ActuatorCommand, VesselState
from plantproc import start_plant, stop
from sitl_plant.scenario import resolve
from sitl_plant.study.simulator import simulate
from swarmproc import line_formation, start_autopilots

DURATION_S = 30.0
IMPAIRED = ["impairments.own_state.enabled=true", "impairments.thrusters.enabled=true",
            "impairments.model.enabled=true"]
# what the follower autopilots are told to run: lag compensation and the navigation filter
ONBOARD = {"ACT_LAG_U_S": 0.5, "ACT_LAG_R_S": 0.5, "NAV_ENABLE": 1, "NAV_LATENCY_S": 0.02}
# sim vs processes: the same models and draws; what differs is the leader, which the processes get
# over MAVLink (1e-7 deg, cm/s, 10 Hz, extrapolated) and the simulator exactly (measured: up to 7 mm
# without impairments). The impairments themselves move the followers by far more than this.
AGREE_M = 0.01


def _plant_log(path):
    truth, meas, held, applied = {}, {}, {}, {}
    with open(path, "rb") as f:
        for _, ch, m in make_reader(f).iter_messages():
            kind = ch.topic.split("/")[-1]
            if kind in ("state", "state_measured"):
                s = VesselState.FromString(m.data)
                (truth if kind == "state" else meas).setdefault(s.vessel_id, {})[s.stamp_ns] = s
            elif kind in ("cmd_held", "cmd_applied"):
                c = ActuatorCommand.FromString(m.data)
                (held if kind == "cmd_held" else applied).setdefault(c.vessel_id, {})[c.stamp_ns] = c
    return truth, meas, held, applied


def test_impaired_lockstep_run_matches_the_simulator_and_logs_its_impairments(tmp_path):
    scn = resolve("paper-line", "practical", IMPAIRED + [f"duration_s={DURATION_S}"]
                  + [f"controller.{k.lower()}={v}" for k, v in ONBOARD.items()])
    params = {k.upper(): v for k, v in scn.follower_controller().as_dict().items() if k.startswith("mdl_")}
    zport, cfgs, logs = line_formation(tmp_path)
    for vid, ang in ((2, 90.0), (3, -90.0)):  # the same followers, told the mismatched hull and the onboard settings
        text = cfgs[vid].read_text()
        extra = "\n".join(f"{k} = {v!r}" for k, v in {**params, **ONBOARD}.items())
        cfgs[vid].write_text(text.rstrip("\n") + "\n" + extra + "\n")
    plant = start_plant(zport, "--scenario", "paper-line", "--pacing", "lockstep", "--duration", str(DURATION_S),
                        "--mcap", str(logs / "plant.mcap"), "--wait-autopilots", "2",
                        *[a for s in IMPAIRED for a in ("--set", s)], ready=False)
    aps = start_autopilots(cfgs[v] for v in (1, 2, 3))
    try:
        _, err = plant.communicate(timeout=240)
    finally:
        rcs = [stop(a, signal.SIGTERM)[0] for a in aps]
    assert plant.returncode == 0 and "lockstep timeouts 0" in err, err[-2000:]
    assert rcs == [0, 0, 0]
    truth, meas, held, applied = _plant_log(logs / "plant.mcap")
    ref = simulate(scn)
    nominal = simulate(resolve("paper-line", "practical", [f"duration_s={DURATION_S}"]
                               + [f"controller.{k.lower()}={v}" for k, v in ONBOARD.items()]))
    h_ns = int(round(scn.physics_step_s * 1e9))
    os_cfg, thr = scn.impairments.own_state, scn.impairments.thrusters
    for i, vid in enumerate((2, 3)):
        # 1. the same run: true positions at every control tick
        stamps = np.round(ref.t_s * 1e9 / h_ns).astype(int) * h_ns
        got = np.array([[truth[vid][s].x_n_m, truth[vid][s].y_e_m] for s in stamps])
        diff = np.max(np.hypot(*(got - ref.state[:, i, :2]).T))
        effect = np.max(np.hypot(*(ref.state[:, i, :2] - nominal.state[:, i, :2]).T))
        assert diff < AGREE_M and effect > 10 * AGREE_M, (vid, diff, effect)
        # 2. the noise the autopilot was sent: sigma per channel, against the truth latency_s earlier
        lag_ns = int(round(os_cfg.latency_s * 1e9 / h_ns)) * h_ns
        ks = [s for s in sorted(meas[vid]) if s - lag_ns in truth[vid] and s > 1e9]
        e = np.array([[meas[vid][s].psi_rad - truth[vid][s - lag_ns].psi_rad,
                       meas[vid][s].u_ms - truth[vid][s - lag_ns].u_ms,
                       meas[vid][s].r_rads - truth[vid][s - lag_ns].r_rads] for s in ks])
        e[:, 0] = np.remainder(e[:, 0] + math.pi, 2 * math.pi) - math.pi
        assert len(ks) > 1000
        assert np.std(e[:, 0]) == pytest.approx(os_cfg.heading_sigma_rad, rel=0.1)
        assert np.std(e[:, 1]) == pytest.approx(os_cfg.velocity_sigma_ms, rel=0.1)
        assert np.std(e[:, 2]) == pytest.approx(os_cfg.yaw_rate_sigma_rads, rel=0.1)
        # 3. the thruster lag: a[k+1] - a[k] = (1 - exp(-h/T)) (c[k] - a[k]), T read back by least squares
        ts = sorted(held[vid])
        c = np.array([held[vid][s].tau_u_n for s in ts])
        a = np.array([applied[vid][s].tau_u_n for s in ts])
        da, gap = a[2:] - a[1:-1], c[1:-1] - a[1:-1]
        beta = float(np.dot(gap, da) / np.dot(gap, gap))
        t_fit = -scn.physics_step_s / math.log(1.0 - beta)
        assert t_fit == pytest.approx(thr.lag_u_s, rel=0.1), t_fit
