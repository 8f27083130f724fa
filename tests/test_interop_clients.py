"""Interop with the real clients, unmodified, against live processes (issue 11): MAVSDK-Python
(PyPI, its bundled C++ library; driven by tests/helpers/mavsdk_client.py in its own process) and
MAVProxy headless, against the one-command swarm (deploy/sitl/swarm.sh: virtual leader 1,
followers 2 and 3) and against a formation whose vessel 2 runs the leader role (missions)."""

import json
import os
import re
import signal
import subprocess
import sys
import time
from contextlib import contextmanager

from autopilot.param_store import ALL_PARAMS
from conftest import ROOT
from mavproxyproc import MavProxy
from plantproc import HELPERS, free_port, start_plant, stop, tcp_base_port
from swarmproc import start_autopilot, write_vessel_config


@contextmanager
def live_swarm(tmp_path, base: int, gport: int | None = None):
    """The swarm in real time on free ports; yields the GCS port; Ctrl-C at the end."""
    gport = gport or free_port()
    sw = subprocess.Popen([str(ROOT / "deploy" / "sitl" / "swarm.sh"), "--log-dir", str(tmp_path / "run"),
                           "--gcs-port", str(gport), "--zenoh-port", str(free_port()),
                           "--tcp-port", str(tcp_base_port()), "--peer-base-port",
                           str(base + (os.getpid() % 500) * 40)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                          text=True, start_new_session=True)
    try:
        end = time.monotonic() + 90
        while time.monotonic() < end and not sw.stdout.readline().startswith("ready"):
            assert sw.poll() is None, sw.stderr.read()[-2000:]
        yield gport
    finally:
        os.killpg(sw.pid, signal.SIGINT)
        sw.communicate(timeout=60)


@contextmanager
def leader_formation(tmp_path):
    """Real time: the plant (paper-line), vessel 2 in the leader role, vessel 3 following it; the
    GCS port gets both."""
    zport, gport, peer3, logs = free_port(), free_port(), free_port(), tmp_path / "logs"
    logs.mkdir()
    lead = write_vessel_config(tmp_path / "v2.toml", 2, "leader", [f"udpout:127.0.0.1:{gport}",
                                                                   f"udpout:127.0.0.1:{peer3}"], zport, "realtime",
                               logs, {"LEAD_PATH": 0, "LEAD_SPEED_MS": 2.0, "LEAD_RADIUS_M": 10.0})
    foll = write_vessel_config(tmp_path / "v3.toml", 3, "follower", [f"udpout:127.0.0.1:{gport}",
                                                                     f"udpin:127.0.0.1:{peer3}"], zport, "realtime",
                               logs, {"FOLL_SYSID": 2, "FORM_DIST_M": 8.0, "FORM_ANG_DEG": -90.0})
    plant = start_plant(zport, "--scenario", "paper-line")
    aps = [start_autopilot(lead), start_autopilot(foll)]
    try:
        yield gport, logs
    finally:
        for a in aps:
            stop(a, signal.SIGINT)
        stop(plant, signal.SIGINT)


def _mavsdk(port: int, scenario: str, timeout_s: float = 150) -> dict:
    p = subprocess.run([sys.executable, str(HELPERS / "mavsdk_client.py"), str(port), scenario], capture_output=True,
                       text=True, timeout=timeout_s)
    assert p.returncode == 0, p.stdout[-2000:] + p.stderr[-3000:]
    return json.loads(p.stdout.strip().splitlines()[-1])


def test_mavsdk_modes_params_health_arming_against_a_live_swarm(tmp_path):
    with live_swarm(tmp_path, 24000) as gport:
        r = _mavsdk(gport, "swarm")
    print(json.dumps(r))
    assert r["autopilot"] == "ARDUPILOT", json.dumps(r)  # MAVSDK takes the vessel for ArduPilot
    # telemetry.health(): the standard "wait until healthy" loop ends
    assert r["health"] == {"global": True, "home": True, "armable": True}, json.dumps(r)
    assert r["gps_fix"] == "RTK_FIXED", json.dumps(r)  # the plant is RTK-grade truth (state.fix_type)
    assert r["battery"]["v"] > 500 and 90 <= r["battery"]["pct"] <= 100, json.dumps(r)  # the SITL pack, not 0 V
    # the real mode, by name; the swarm's follower armed itself once its checks passed
    assert r["armed_at_start"] and r["mode_follow"] == "FOLLOW_ME", json.dumps(r)
    # parameters: integers and floats decoded right (C_CAST, as MAVSDK does for ArduPilot)
    assert r["foll_sysid"] == 1 and r["fs_lead_act"] == 1, json.dumps(r)  # not 1065353216
    assert r["form_dist"] == 5.0 and r["form_dist_set"] == 6.5, json.dumps(r)
    # HOLD by MAVSDK's hold(); RTL and LAND refused as UNSUPPORTED and the mode stays HOLD
    assert r["hold"] == "SUCCESS" and r["mode_after_hold"] == "HOLD", json.dumps(r)
    assert r["rtl"] == "UNSUPPORTED" and r["land"] == "UNSUPPORTED" and r["mode_after_rtl"] == "HOLD", json.dumps(r)
    assert r["disarm"] == "SUCCESS" and r["armed_after_disarm"] is False and r["arm"] == "SUCCESS", json.dumps(r)
    # arming refused by the pre-arm check "no leader fix" (MAV_RESULT_TEMPORARILY_REJECTED)
    assert r["arm_no_leader"] == "COMMAND_DENIED" and r["armed_after_refusal"] is False, json.dumps(r)
    assert r["mission_upload_follower"] == "UNSUPPORTED", json.dumps(r)  # a follower flies no missions
    # the virtual leader refuses what it cannot honour, and keeps moving
    assert r["relay_mode"] == "MISSION" and r["relay_hold"] == "UNSUPPORTED" and r["relay_disarm"] == "UNSUPPORTED", json.dumps(r)
    assert r["relay_mode_after"] == "MISSION" and r["relay_armed_after"] is True, json.dumps(r)


def test_mavsdk_mission_upload_download_start_and_progress_on_a_leader(tmp_path):
    with leader_formation(tmp_path) as (gport, logs):
        r = _mavsdk(gport, "mission")
        stored = json.loads((logs / "mission-2.json").read_text())  # persisted (then cleared by the client)
    assert r["upload"] == "SUCCESS", json.dumps(r)
    # item 0 is home (ArduPilot numbering), then the three waypoints as sent, to the 1e-7 deg of MAVLink
    assert len(r["download"]) == 4 and all(abs(a - c) < 2e-7 and abs(b - d) < 2e-7
                                           for (a, b), (c, d) in zip(r["download"][1:], r["sent"])), json.dumps(r)
    assert r["armed"] and r["start"] == "SUCCESS" and r["mode"] == "MISSION", json.dumps(r)
    # MAVSDK counts home as its item 0 too: 4 items; current 2 = waypoint 1 reached (MISSION_ITEM_REACHED)
    assert r["progress"] is not None and r["progress"][0] >= 2 and r["progress"][1] == 4, json.dumps(r)
    assert r["clear"] == "SUCCESS" and stored["items"] == [], (r, stored)


def test_mavproxy_modes_params_arming_and_no_false_warnings_against_a_live_swarm(tmp_path):
    """MAVProxy listening before the swarm starts (so it sees every message from the first):
    modes by name, RTL refused, int and float params, arm/disarm, battery; none of the false
    warnings the issue lists, and no "leader lost" at a real-time start."""
    gport = free_port()
    mp = MavProxy(gport, 2, tmp_path)
    try:
        with live_swarm(tmp_path, 25000, gport):
            assert mp.wait("Detected vehicle 2:1", 30) and mp.wait("FOLLOW>", 30), mp.text[-2000:]
            assert mp.wait(f"Received {len(ALL_PARAMS)} parameters", 60), mp.text[-2000:]
            loaded = mp.mark()
            # the shipped parameter metadata, read by MAVProxy's own `param help`
            m = mp.send(f"param set_xml_filepath {ROOT / 'autopilot' / 'metadata' / 'apm.pdef.xml'}")
            mp.send("param help FS_LEAD_ACT")
            assert mp.wait("continue", 10, m), mp.since(m)
            helptext = mp.since(m)
            assert "leader-lost action" in helptext and re.search(r"0 : hold", helptext), helptext
            m = mp.send("mode HOLD")
            assert mp.wait("DO_SET_MODE: ACCEPTED", 10, m) and mp.wait("Mode HOLD", 10, m), mp.since(m)
            m = mp.send("rtl")
            assert mp.wait("DO_SET_MODE: UNSUPPORTED", 10, m) and "RTL not available" in mp.since(m), mp.since(m)
            assert mp.wait("HOLD>", 5, m), "still HOLD after the refused RTL"
            m = mp.send("param set FORM_DIST_M 6.5")
            mp.send("param set FS_LEAD_ACT 2")
            time.sleep(1.0)
            mp.send("param show FORM_DIST_M")
            mp.send("param show FS_LEAD_ACT")
            assert mp.wait("FS_LEAD_ACT ", 10, m), mp.since(m)
            time.sleep(0.5)
            shown = mp.since(m)
            assert re.search(r"FORM_DIST_M\s+6\.5", shown) and re.search(r"FS_LEAD_ACT\s+2(\.0)?\b", shown), shown
            m = mp.send("disarm")
            assert mp.wait("COMPONENT_ARM_DISARM: ACCEPTED", 10, m), mp.since(m)
            m = mp.send("arm throttle")
            assert mp.wait("COMPONENT_ARM_DISARM: ACCEPTED", 10, m), mp.since(m)
            m = mp.send("mode FOLLOW")
            assert mp.wait("Mode FOLLOW", 10, m), mp.since(m)
            m = mp.send("bat")
            assert mp.wait("Flight battery", 10, m), mp.since(m)
            pct = int(re.search(r"Flight battery:\s+(\d+)%", mp.since(m)).group(1))
            time.sleep(2.0)
    finally:
        text = mp.close()
    assert 90 <= pct <= 100, pct  # the simulated pack, reported in BATTERY_STATUS
    for false_warning in ("fence breach", "leader lost", "Flight battery warning"):
        assert false_warning not in text, (false_warning, text[-3000:])
    after = "\n".join(text.splitlines()[loaded:])
    assert "Arming checks disabled" not in after, after[-3000:]  # ARMING_CHECK = 1: all checks on


def test_mavproxy_wp_upload_download_auto_and_clear_on_a_leader(tmp_path):
    """MAVProxy's `wp` commands against the leader role: a QGC WPL file (home + 3 waypoints)
    loaded and uploaded, listed back identical, flown in AUTO (MISSION_CURRENT advances), cleared."""
    from autopilot.geodesy import GeoOrigin

    o = GeoOrigin(59.4370, 10.4790)
    wps = [o.to_geodetic(x, y) for x, y in ((40.0, 30.0), (40.0, 90.0), (0.0, 100.0))]
    home = o.to_geodetic(0.1, 2.0)
    rows = [f"0\t1\t0\t16\t0\t0\t0\t0\t{home[0]:.8f}\t{home[1]:.8f}\t0\t1"]
    rows += [f"{i}\t0\t3\t16\t0\t0\t0\t0\t{a:.8f}\t{b:.8f}\t0\t1" for i, (a, b) in enumerate(wps, 1)]
    (tmp_path / "survey.txt").write_text("QGC WPL 110\n" + "\n".join(rows) + "\n")
    with leader_formation(tmp_path) as (gport, logs):
        mp = MavProxy(gport, 2, tmp_path)
        try:
            assert mp.wait("Detected vehicle 2:1", 30) and mp.wait("AUTO>", 30), mp.text[-2000:]
            m = mp.send("mode HOLD")
            assert mp.wait("Mode HOLD", 10, m), mp.since(m)
            m = mp.send(f"wp load {tmp_path / 'survey.txt'}")
            assert mp.wait("Sent all 4 waypoints", 20, m) or mp.wait("Loaded 4 waypoints in", 5, m), mp.since(m)
            assert mp.wait("mission: 3 waypoints stored", 10, m), mp.since(m)
            m = mp.send("wp list")
            assert mp.wait("Saved waypoints to", 20, m), mp.since(m)
            listed = [line.split() for line in mp.since(m).splitlines() if line.strip().startswith("16 ")]
            stored = json.loads((logs / "mission-2.json").read_text())["items"]
            m = mp.send("mode AUTO")
            assert mp.wait("Mode AUTO", 10, m), mp.since(m)
            assert mp.wait("waypoint 2", 60, m), mp.since(m)[-2000:]  # MISSION_CURRENT moved on: item 1 reached
            m = mp.send("wp clear")
            assert mp.wait("mission cleared", 10, m), mp.since(m)
            m = mp.send("wp list")
            assert mp.wait("Requesting 1 waypoints", 10, m), mp.since(m)  # home only
        finally:
            text = mp.close()
    assert "PreArm" not in text, text[-2000:]
    assert len(stored) == 3 and all(abs(s["lat_deg"] - a) < 1e-7 and abs(s["lon_deg"] - b) < 1e-7
                                    for s, (a, b) in zip(stored, wps)), stored
    assert len(listed) == 4, listed  # home + 3, as uploaded
    for row, (a, b) in zip(listed[1:], wps):
        assert abs(float(row[2]) - a) < 2e-7 and abs(float(row[3]) - b) < 2e-7, (row, a, b)
