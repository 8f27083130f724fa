"""The one-command swarm and the ground-station tools, against real processes."""

import json
import os
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest

from conftest import ROOT, cli
from gcs_tools.logs import follower_logs
from plantproc import free_port, tcp_base_port


def _swarm(tmp_path, *args, timeout=240):
    log = tmp_path / "run"
    argv = [str(ROOT / "deploy" / "sitl" / "swarm.sh"), "--log-dir", str(log), "--gcs-port", str(free_port()),
            "--zenoh-port", str(free_port()),
            "--tcp-port", str(tcp_base_port()), "--peer-base-port", str(20000 + (os.getpid() % 500) * 40), *args]
    return subprocess.run(argv, capture_output=True, text=True, timeout=timeout), log


@pytest.mark.parametrize("n", [2, 6])
def test_swarm_lockstep_summary_and_logs(tmp_path, n):
    p, log = _swarm(tmp_path, "--lockstep", "--duration", "40", "-n", str(n))
    assert p.returncode == 0, p.stdout[-2000:] + p.stderr[-3000:]
    assert "ready:" in p.stdout
    lines = [l for l in p.stdout.splitlines() if l.strip() and l.split()[0].isdigit()]
    assert len(lines) == n and all(l.rstrip().endswith("yes") for l in lines), p.stdout
    assert "not converged" not in p.stdout
    plant = [l for l in p.stdout.splitlines() if l.startswith("plant: ")]
    assert len(plant) == 1 and plant[0].startswith("plant: 40.0 s of sim time at ") and plant[0].endswith(
        "x real time (lockstep); 0 overruns, 0 commands zeroed as stale, 0 states put late, 0 lockstep timeouts"), plant
    mcaps = sorted(x.name for x in log.glob("*.mcap"))
    assert mcaps == sorted(["plant.mcap"] + [f"autopilot-{i}.mcap" for i in range(1, n + 2)]), "one MCAP per process"
    from mcap.reader import make_reader

    for f in log.glob("*.mcap"):
        with open(f, "rb") as fh:
            s = make_reader(fh).get_summary()
            assert s is not None and s.statistics.message_count > 100, f  # closed with an index
    m = json.loads((log / "metrics.json").read_text())
    assert len(m["vessels"]) == n and all(v["rms_distance_m"] < 0.5 for v in m["vessels"].values())
    r = subprocess.run([cli("usv-gcs"), "report", str(log), "--out", str(tmp_path / "rep")], capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    rep = json.loads((tmp_path / "rep" / "metrics.json").read_text())
    assert rep["vessels"].keys() == m["vessels"].keys()
    assert (tmp_path / "rep" / "trajectories.png").stat().st_size > 10_000


def test_process_death_is_reported_and_exit_nonzero(tmp_path):
    p, log = _swarm(tmp_path, "--lockstep", "--duration", "5", "--scenario", str(tmp_path / "missing.toml"))
    assert p.returncode == 2 and "scenario file not found" in p.stderr


def test_gcs_against_a_running_swarm_formation_change_is_smooth(tmp_path):
    gport = free_port()
    log = tmp_path / "run"
    sw = subprocess.Popen([str(ROOT / "deploy" / "sitl" / "swarm.sh"), "--log-dir", str(log), "--gcs-port", str(gport),
                           "--zenoh-port", str(free_port()),
                           "--tcp-port", str(tcp_base_port()), "--peer-base-port", str(21000 + (os.getpid() % 500) * 40),
                           "--speedup", "2"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                          start_new_session=True)
    try:
        end = time.monotonic() + 90
        while time.monotonic() < end:
            line = sw.stdout.readline()
            if line.startswith("ready"):
                break
            assert sw.poll() is None, sw.stderr.read()
        gcs = [cli("usv-gcs"), "--port", str(gport)]
        st = subprocess.run(gcs + ["status", "--once"], capture_output=True, text=True, timeout=30)
        assert st.returncode == 0, st.stderr
        ids = {int(l.split()[0]) for l in st.stdout.splitlines()[1:]}
        assert ids == {1, 2, 3}, st.stdout
        time.sleep(8.0)  # settle in the first slot (16 s of sim time)
        fm = subprocess.run(gcs + ["formation", "--sysid", "2", "--distance", "9", "--angle", "120"],
                            capture_output=True, text=True, timeout=30)
        assert fm.returncode == 0, fm.stderr
        bad = subprocess.run(gcs + ["param", "set", "FORM_DIST_M", "-1", "--sysid", "3"], capture_output=True,
                             text=True, timeout=30)
        assert bad.returncode == 1 and "refused" in bad.stderr
        # wait (bounded) until the follower reports it is in the new slot, then a little longer
        end = time.monotonic() + 90
        while time.monotonic() < end:
            st = subprocess.run(gcs + ["status", "--once", "--listen", "1"], capture_output=True, text=True, timeout=30)
            row = [l.split() for l in st.stdout.splitlines()[1:] if l.split() and l.split()[0] == "2"]
            if row and row[0][7] != "nan" and abs(float(row[0][7])) < 0.2:
                break
        time.sleep(5.0)
    finally:
        os.killpg(sw.pid, signal.SIGINT)
        out, err = sw.communicate(timeout=60)
    assert sw.returncode == 0, err[-2000:]
    pids = json.loads((log / "pids.json").read_text())
    assert len(pids) == 4
    for name, pid in pids.items():
        assert not Path(f"/proc/{pid}").exists() or "zombie" in Path(f"/proc/{pid}/status").read_text().lower(), \
            f"{name} (pid {pid}) left behind after Ctrl-C"
    lg = {x.sysid: x for x in follower_logs(log)}[2]
    assert float(lg.params["FORM_DIST_M"]) == 9.0, "the change was persisted"
    kept = tmp_path / "instance-0" / "params-2.json"  # beside the run folder, for the next run of instance 0
    assert json.loads(kept.read_text())["FORM_DIST_M"] == 9.0
    ok = np.isfinite(lg.dist_m)
    t, d, u = lg.t_s[ok], lg.dist_m[ok], lg.state[ok, 3]
    # the slot moved from (5 m, 90 deg) to (9 m, 120 deg): the follower reaches it ...
    assert abs(d[-1] - 9.0) < 0.5
    # ... without a surge-speed jump: from the moment it leaves the old slot, the speed stays
    # within 2 m/s of the leader's 2 m/s (the backstepping law would ask for k1 * 4 m more)
    settled_old = (t > 10.0) & (np.abs(d - 5.0) < 0.3)
    assert settled_old.any(), "was in the first slot before the change"
    start = np.nonzero((t > t[settled_old][0]) & (np.abs(d - 5.0) > 0.3))[0][0]
    peak = float(np.max(u[start:]))
    assert peak < 4.0, peak
    print(f"peak surge speed after the formation change: {peak:.2f} m/s (leader 2.00 m/s)")


def test_mavproxy_sees_every_vessel_of_the_swarm(tmp_path):
    from mavproxyproc import MavProxy

    gport = free_port()
    log = tmp_path / "run"
    sw = subprocess.Popen([str(ROOT / "deploy" / "sitl" / "swarm.sh"), "--log-dir", str(log), "--gcs-port", str(gport),
                           "--zenoh-port", str(free_port()),
                           "--tcp-port", str(tcp_base_port()), "--peer-base-port", str(22000 + (os.getpid() % 500) * 40)],
                          stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        end = time.monotonic() + 90
        while time.monotonic() < end and not sw.stdout.readline().startswith("ready"):
            assert sw.poll() is None
        mp = MavProxy(gport, None, tmp_path)  # detects each vehicle on its first heartbeat: wait for all
        end = time.monotonic() + 45
        while time.monotonic() < end and not all(f"Detected vehicle {sid}:1" in mp.text for sid in (1, 2, 3)):
            time.sleep(0.2)
        text = mp.close()
    finally:
        os.killpg(sw.pid, signal.SIGINT)
        sw.communicate(timeout=60)
    for sid in (1, 2, 3):
        assert f"Detected vehicle {sid}:1" in text, text[-2000:]


def test_lockstep_swarm_is_deterministic(tmp_path):
    """Two lockstep runs of the paper line give the same logs, message for message, apart from
    the wall-clock fields (DESIGN.md: lockstep makes runs deterministic)."""
    from gcs_tools.logs import content_digest

    digests = []
    for i in (1, 2):
        p, log = _swarm(tmp_path / str(i), "--lockstep", "--duration", "20")
        assert p.returncode == 0, p.stdout[-2000:] + p.stderr[-3000:]
        digests.append(content_digest(log))
    a, b = digests
    assert a.keys() == b.keys() and len(a) >= 18, sorted(a)
    differ = [k for k in a if a[k] != b[k]]
    assert not differ, f"channels that differ between two identical lockstep runs: {differ}"
    assert a[("plant.mcap", "usv/2/state")][1] == 2001, "every physics tick recorded"
    assert a[("autopilot-1.mcap", "usv/1/status")][1] == 1001, "the relay served every state tick"


def _mavlink_sysids(sock, stop) -> set[int]:
    """Source sysids of the MAVLink 2 frames arriving on sock (a datagram: one vessel's frames) until stop."""
    seen = set()
    while not stop.is_set():
        try:
            data = sock.recv(65535)
        except OSError:
            continue
        if len(data) > 5 and data[0] == 0xFD:
            seen.add(data[5])
    return seen


def test_two_instances_at_once_never_cross(tmp_path):
    """Two lockstep swarms at once on the same base ports, instances 0 and 1, with different
    follower counts: both converge, each GCS port hears only its own vessels, and neither plant
    rejected a command or waited in vain (what a crossing swarm's commands cause)."""
    import socket
    import threading

    from mcap.reader import make_reader

    gbase, zbase, pbase = free_port(), free_port(), 24000 + (os.getpid() % 150) * 250
    counts = {0: 2, 1: 3}
    socks, stop, heard, threads = {}, threading.Event(), {}, []
    for i in counts:
        socks[i] = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        socks[i].bind(("127.0.0.1", gbase + 10 * i))  # the instance's GCS port, as a ground station would
        socks[i].settimeout(0.2)
        threads.append(threading.Thread(target=lambda i=i: heard.__setitem__(i, _mavlink_sysids(socks[i], stop))))
        threads[-1].start()
    procs = {i: subprocess.Popen([str(ROOT / "deploy" / "sitl" / "swarm.sh"), "-I", str(i), "--count", str(n),
                                  "--lockstep", "--duration", "40", "--log-dir", str(tmp_path / f"run{i}"),
                                  "--gcs-port", str(gbase), "--zenoh-port", str(zbase),
                                  "--tcp-port", str(tcp_base_port()), "--peer-base-port", str(pbase)],
                                 stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for i, n in counts.items()}
    try:
        out = {i: p.communicate(timeout=400) for i, p in procs.items()}
    finally:
        for p in procs.values():
            if p.poll() is None:
                p.kill()
        stop.set()
        for t in threads:
            t.join()
        for s in socks.values():
            s.close()
    for i, n in counts.items():
        (stdout, stderr), p = out[i], procs[i]
        assert p.returncode == 0, f"instance {i}: " + stdout[-2000:] + stderr[-3000:]
        rows = [l for l in stdout.splitlines() if l.strip() and l.split()[0].isdigit()]
        assert len(rows) == n and all(l.rstrip().endswith("yes") for l in rows), stdout
        assert heard[i] == set(range(1, n + 2)), f"GCS port of instance {i} heard sysids {sorted(heard[i])}"
        with open(tmp_path / f"run{i}" / "plant.mcap", "rb") as f:
            meta = {m.name: m.metadata for m in make_reader(f).iter_metadata()}
        counters = {k: int(v) for k, v in meta["counters"].items()}
        assert not {k: v for k, v in counters.items() if k.startswith("rejected") and v}, counters
        assert counters.get("lockstep_timeouts", 0) == 0, counters


def test_swarm_leader_link_impaired_on_the_wire(tmp_path):
    """--leader-link puts a proxy on each follower's MAVLink link from the leader: the followers
    still hold their slots, and each proxy decimated, lost and passed about what was asked."""
    spec = "loss=0.2,latency_ms=100,rate_hz=5,burst=2"
    bad, _ = _swarm(tmp_path, "--lockstep", "--leader-link", spec, timeout=60)
    assert bad.returncode == 2 and "--leader-link" in bad.stderr and "lockstep" in bad.stderr
    p, log = _swarm(tmp_path, "--speedup", "2", "--duration", "40", "--leader-link", spec, timeout=240)
    assert p.returncode == 0, p.stdout[-2000:] + p.stderr[-3000:]
    lines = [l for l in p.stdout.splitlines() if l.strip() and l.split()[0].isdigit()]
    assert len(lines) == 2 and all(l.rstrip().endswith("yes") for l in lines), p.stdout
    import ast

    for vid in (2, 3):
        text = (log / f"link-proxy-{vid}.log").read_text()
        counts = ast.literal_eval(text.split("usv-link-proxy: ")[-1].strip())
        kept = counts["sent"] + counts["lost"]
        assert kept == pytest.approx(5 * 40, rel=0.1), counts  # 5 Hz of sim time (10 Hz wall at --speedup 2)
        assert 0.05 < counts["lost"] / kept < 0.4, counts
        assert counts["decimated"] > kept / 2, counts  # the relay sends 10 Hz
        cfg = (log / f"vessel-{vid}.toml").read_text()
        assert "LEAD_LATENCY_S = 0.1" in cfg and "LEAD_EXTRAP_S = 1.2" in cfg


def test_a_follower_off_its_slot_is_told_why_in_the_summary(tmp_path):
    """A leader link that loses 90 % of the leader's frames, in bursts of ~12 s: the followers spend
    much of the run in the leader-lost fail-safe and cannot hold their slots. The summary's NO
    names the bound each failed, with its numbers, and the fail-safe time, which is the log's own
    count of fail-safe ticks over the loop rate."""
    from gcs_tools.mcap_files import McapLog

    from autopilot.msgs import ControllerStatus

    p, log = _swarm(tmp_path, "--speedup", "2", "--duration", "30", "--leader-link", "loss=0.9,rate_hz=5,burst=60",
                    timeout=240)
    assert p.returncode == 0, p.stdout[-2000:] + p.stderr[-3000:]
    lines = [l for l in p.stdout.splitlines() if l.strip() and l.split()[0].isdigit()]
    assert len(lines) == 2 and all(l.rstrip().endswith("NO") for l in lines), p.stdout
    m = json.loads((log / "metrics.json").read_text())
    for vid in (2, 3):
        status = [ControllerStatus.FromString(x.data) for _, _, x in McapLog(log / f"autopilot-{vid}.mcap").messages(
            {f"usv/{vid}/status"})]
        failsafe_s = sum(s.failsafe for s in status) / 50.0
        assert failsafe_s > 2.0 and m["loop"][str(vid)]["failsafe_s"] == pytest.approx(failsafe_s, abs=0.1), failsafe_s
        why = [l for l in p.stdout.splitlines() if l.startswith(f"  sysid {vid} not converged: ")]
        assert len(why) == 1 and "m in the last 20 s (settle_dist_m = " in why[0], p.stdout
        assert f"{m['loop'][str(vid)]['failsafe_s']:.1f} s of the run in the leader-lost fail-safe" in why[0], why
        stale_s = m["loop"][str(vid)]["state_stale_s"]
        assert (f"{stale_s:.1f} s of the run on a stale own state" in why[0]) == (stale_s >= 0.1), why
    # the plant kept the pace asked (--speedup 2), measured over its own log's wall-clock span (a
    # loaded machine may make it overrun once or twice: the counters are read, not required zero)
    plant = [l for l in p.stdout.splitlines() if l.startswith("plant: 30.0 s of sim time at ")]
    assert len(plant) == 1 and "x real time (real time, 2x asked); " in plant[0] and " overruns, " in plant[0], p.stdout
    # never faster than asked; slower by what overruns cost (each moves the plant's time origin)
    assert 1.7 < float(plant[0].split(" at ")[1].split("x")[0]) < 2.02, plant


def test_every_vessel_serves_mavlink_over_tcp_one_client_after_another(tmp_path):
    """ArduPilot SITL's TCP layout: vessel <sysid> on tcp_base + sysid - 1; a client gets that
    vessel's heartbeats and parameter answers, and after it hangs up the next client is served."""
    from pymavlink import mavutil

    tcp_base = tcp_base_port()
    log = tmp_path / "run"
    sw = subprocess.Popen([str(ROOT / "deploy" / "sitl" / "swarm.sh"), "--log-dir", str(log), "--gcs-port",
                           str(free_port()), "--zenoh-port", str(free_port()), "--peer-base-port",
                           str(24000 + (os.getpid() % 500) * 40), "--tcp-port", str(tcp_base), "--duration", "60"],
                          stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        end, lines = time.monotonic() + 90, []
        while time.monotonic() < end and not (lines and lines[-1].startswith("  MAVLink TCP")):
            lines.append(sw.stdout.readline())
            assert sw.poll() is None, sw.stderr.read()
        assert lines[-1].strip().endswith(f"1: {tcp_base}, 2: {tcp_base + 1}, 3: {tcp_base + 2}"), lines
        for client in range(2):  # the second connects after the first hung up
            for sysid in (1, 2, 3):
                c = mavutil.mavlink_connection(f"tcp:127.0.0.1:{tcp_base + sysid - 1}", source_system=250 + client)
                try:
                    hb = c.recv_match(type="HEARTBEAT", blocking=True, timeout=10)
                    assert hb is not None and hb.get_srcSystem() == sysid, (client, sysid, hb)
                    c.mav.param_request_read_send(sysid, 1, b"FOLL_SYSID", -1)
                    pv = c.recv_match(type="PARAM_VALUE", blocking=True, timeout=10)
                    assert pv is not None and pv.get_srcSystem() == sysid and pv.param_id == "FOLL_SYSID", pv
                finally:
                    c.close()
    finally:
        os.killpg(sw.pid, signal.SIGINT)
        sw.communicate(timeout=60)
    assert sw.returncode == 0


def test_a_signed_swarm_never_steers_by_an_unsigned_spoofed_leader(tmp_path):
    """--signing-key: every vessel signs with one key; unsigned fixes in the leader's name (a
    10 km jump, 20 Hz, to each follower's leader port) are refused before the plausibility gate,
    so the followers hold their slots with no failsafe, and the refusals are counted."""
    import socket

    from pymavlink.dialects.v20 import common as mav

    from autopilot.msgs import ControllerStatus
    from gcs_tools.mcap_files import McapLog

    missing, _ = _swarm(tmp_path, "--lockstep", "--signing-key", str(tmp_path / "nope.key"), timeout=60)
    assert missing.returncode == 2 and "--signing-key" in missing.stderr and "Traceback" not in missing.stderr
    key = tmp_path / "swarm.key"
    key.write_text("correct horse battery staple\n")
    peer_base = 20000 + (os.getpid() % 500) * 40
    log = tmp_path / "run"
    argv = [str(ROOT / "deploy" / "sitl" / "swarm.sh"), "--log-dir", str(log), "--gcs-port", str(free_port()),
            "--zenoh-port", str(free_port()), "--tcp-port", str(tcp_base_port()), "--peer-base-port", str(peer_base),
            "--speedup", "2", "--duration", "40", "--signing-key", str(key)]
    sw = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    spoofer = mav.MAVLink(None, srcSystem=1, srcComponent=1)  # the leader's sysid, no key
    tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sent = 0
    try:
        while not sw.stdout.readline().startswith("ready"):
            assert sw.poll() is None, sw.stderr.read()[-3000:]
        end = time.monotonic() + 12.0
        while time.monotonic() < end:
            for vid in (2, 3):
                fix = spoofer.global_position_int_encode(sent, 474_877_418, 85_455_939, 0, 0, 200, 0, 0, 0)
                tx.sendto(bytes(fix.pack(spoofer)), ("127.0.0.1", peer_base + vid))
                sent += 1
            time.sleep(0.05)
        out, err = sw.communicate(timeout=180)
    finally:
        tx.close()
        if sw.poll() is None:
            sw.send_signal(signal.SIGINT)
            sw.wait(timeout=30)
    assert sw.returncode == 0, out[-2000:] + err[-3000:]
    lines = [l for l in out.splitlines() if l.strip() and l.split()[0].isdigit()]
    assert len(lines) == 2 and all(l.rstrip().endswith("yes") for l in lines), out
    for vid in (2, 3):
        assert f'signing_key_file = "{key}"' in (log / f"vessel-{vid}.toml").read_text()
        lg = McapLog(log / f"autopilot-{vid}.mcap")
        status = [ControllerStatus.FromString(m.data) for _, _, m in lg.messages({f"usv/{vid}/status"})]
        assert status and not any(s.failsafe for s in status), "the spoof never put a follower in failsafe"
        counters = {k: int(v) for k, v in lg.metadata["counters"].items()}
        assert counters.get("unsigned_refused", 0) >= 0.9 * sent / 2, (sent, counters)
        assert counters.get("leader_jump", 0) == 0, counters  # refused before the gate: it never saw them


def test_ticks_on_a_frozen_own_state_are_not_formation_measurements():
    """The plant stops at the end of a real-time run and the loop ticks on until its SIGINT: those
    ticks pair a frozen hull with a leader estimate that moved on (the summary once called such a
    run's final error 0.3 m, and the steadiness rule 'not converged'); they are left out."""
    from gcs_tools.logs import FollowerLog

    t = np.r_[np.arange(0.0, 40.0, 0.02), [40.0] * 10]
    dist = np.r_[np.full(2001, 6.0), 6.0 + 0.025 * np.arange(1, 10)]  # the plant's last step at t = 40 s, then frozen
    dist[100] = np.nan
    z = np.zeros((len(t), 6))
    lg = FollowerLog(2, "follower", t, dist, np.zeros(len(t)), z, z[:, :2], z, np.zeros(len(t)), np.zeros(len(t)),
                     np.zeros(len(t)), np.zeros(len(t), bool))
    m = lg.measured
    assert m.sum() == 2000 - 1 + 1  # every tick up to the plant's last step (t = 40 s, once), not the NaN
    assert np.all(dist[m] == 6.0) and not m[-9:].any()


def test_plant_line_reads_the_index_and_says_when_there_is_none(tmp_path):
    """The summary's plant line comes from plant.mcap's index; a plant killed before its index
    was written gets a line that says its counters were not read, not a crash or made-up zeros."""
    from autopilot.msgs import SimClock
    from autopilot.recorder import McapRecorder
    from gcs_tools.logs import plant_line

    assert plant_line(tmp_path) is None  # no plant log at all
    rec = McapRecorder(tmp_path / "plant.mcap")
    rec.add_metadata("scenario", {"name": "paper-line", "pacing": "realtime", "speedup": 1.0, "physics_step_s": 0.01})
    for k in range(3):  # the log spans 2 s of wall clock; the counters say 300 ticks of 0.01 s
        rec.write("sim/clock", SimClock(tick=k), k * 10_000_000, wall_time_ns=1_000_000_000 * k)
    rec.add_metadata("counters", {"ticks": 300, "stale_events": 4, "lockstep_timeouts": 0, "overruns": 7, "states_late": 2})
    rec.close()
    assert plant_line(tmp_path) == ("plant: 3.0 s of sim time at 1.50x real time (real time, 1x asked); 7 overruns, "
                                    "4 commands zeroed as stale, 2 states put late, 0 lockstep timeouts")
    data = (tmp_path / "plant.mcap").read_bytes()
    (tmp_path / "plant.mcap").write_bytes(data[: len(data) // 2])  # killed: no summary, no footer
    assert plant_line(tmp_path).startswith("plant: counters not read (")
