"""Onboard deployment: the wheel, an offline install into a staging root, the systemd unit, and
the installed autopilot flying the formation when started from the unit's ExecStart line."""

import math
import re
import shutil
import signal
import subprocess
import sys

import pytest

from conftest import ROOT
from plantproc import free_port, start_plant, stop
from swarmproc import follower_log_metrics, start_autopilot, write_vessel_config

UNIT = ROOT / "deploy" / "onboard" / "usv-autopilot@.service"


@pytest.fixture(scope="module")
def staged(tmp_path_factory):
    d = tmp_path_factory.mktemp("deploy")
    wheels = d / "wheels"
    b = subprocess.run([sys.executable, "-m", "build", "--wheel", "--outdir", str(wheels), str(ROOT)],
                       capture_output=True, text=True, timeout=600)
    assert b.returncode == 0, b.stderr[-3000:]
    whl = list(wheels.glob("usv_formation_autopilot-*.whl"))
    assert len(whl) == 1
    # every dependency as a wheel next to it, so the install below needs no index
    w = subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", str(whl[0]), "-w", str(wheels)],
                       capture_output=True, text=True, timeout=600)
    assert w.returncode == 0, w.stderr[-3000:]
    stage = d / "root"
    inst = [str(ROOT / "deploy" / "onboard" / "install.sh"), "--prefix", str(stage), "--wheel-dir", str(wheels),
            "--no-index"]
    for _ in range(2):  # idempotent
        r = subprocess.run(inst, capture_output=True, text=True, timeout=600)
        assert r.returncode == 0, r.stderr[-3000:]
    return stage, wheels


def test_wheel_pulls_only_onboard_dependencies(staged):
    _, wheels = staged
    names = {p.name.split("-")[0].lower() for p in wheels.glob("*.whl")}
    assert {"numpy", "pymavlink", "eclipse_zenoh", "mcap", "protobuf", "foxglove_schemas_protobuf", "fastcrc"} <= names
    assert not names & {"matplotlib", "mavproxy", "pytest", "hypothesis", "grpcio_tools", "foxglove_sdk"}, names


def test_staged_tree_and_check_config(staged):
    stage, _ = staged
    for rel in ("opt/usv-autopilot/bin/usv-autopilot", "etc/usv-autopilot/example.toml",
                "etc/usv-autopilot/zenoh-peer.json5", "etc/systemd/system/usv-autopilot@.service",
                "usr/lib/tmpfiles.d/usv-autopilot.conf", "var/lib/usv-autopilot", "var/log/usv-autopilot",
                "opt/usv-autopilot/README-onboard.md"):
        assert (stage / rel).exists(), rel
    exe = str(stage / "opt/usv-autopilot/bin/usv-autopilot")
    v = subprocess.run([exe, "--version"], capture_output=True, text=True)
    assert v.returncode == 0 and "0.1.0" in v.stdout
    ok = subprocess.run([exe, "--config", str(ROOT / "deploy/onboard/example.toml"), "--check-config"],
                        capture_output=True, text=True)
    assert ok.returncode == 0, ok.stderr
    bad = stage / "etc/usv-autopilot/bad.toml"
    bad.write_text((ROOT / "deploy/onboard/example.toml").read_text().replace("rate_hz = 50.0", "rate_hz = -5.0"))
    r = subprocess.run([exe, "--config", str(bad), "--check-config"], capture_output=True, text=True)
    assert r.returncode == 2 and "loop.rate_hz" in r.stderr
    # the onboard venv has no simulator or plotting extras
    m = subprocess.run([str(stage / "opt/usv-autopilot/bin/python"), "-c", "import matplotlib"], capture_output=True)
    assert m.returncode != 0


def test_systemd_analyze_verify_unit(staged, tmp_path):
    stage, _ = staged
    assert shutil.which("systemd-analyze"), ".ci/run installs Debian's systemd when it is missing"
    text = UNIT.read_text().replace("/opt/usv-autopilot", str(stage / "opt/usv-autopilot"))
    inst = tmp_path / "usv-autopilot@boat2.service"
    inst.write_text(text)
    r = subprocess.run(["systemd-analyze", "verify", str(inst)], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0 and not r.stderr.strip(), r.stderr
    for key in ("NoNewPrivileges=yes", "ProtectSystem=strict", "StateDirectory=usv-autopilot",
                "LogsDirectory=usv-autopilot", "Restart=on-failure", "KillSignal=SIGINT"):
        assert key in text


def test_installed_autopilot_from_execstart_flies_the_formation(staged, tmp_path):
    stage, _ = staged
    exec_start = re.search(r"^ExecStart=(.+)$", UNIT.read_text(), re.M).group(1)
    zport, logs = free_port(), tmp_path / "logs"
    logs.mkdir()
    peers = {2: free_port(), 3: free_port()}
    etc = stage / "etc/usv-autopilot"
    for vid, ang in ((2, 90.0), (3, -90.0)):
        write_vessel_config(etc / f"boat{vid}.toml", vid, "follower", [f"udpin:127.0.0.1:{peers[vid]}"], zport,
                            "lockstep", logs, {"FORM_DIST_M": 5.0, "FORM_ANG_DEG": ang})
    relay = write_vessel_config(tmp_path / "v1.toml", 1, "virtual-leader",
                                [f"udpout:127.0.0.1:{p}" for p in peers.values()], zport, "lockstep", logs, {})
    plant = start_plant(zport, "--scenario", "paper-line", "--pacing", "lockstep", "--duration", "60",
                        "--wait-autopilots", "2", ready=False)
    procs = [start_autopilot(relay)]
    from plantproc import _wait_line

    for vid in (2, 3):
        argv = (exec_start.replace("/opt/usv-autopilot", str(stage / "opt/usv-autopilot"))
                .replace("/etc/usv-autopilot", str(etc)).replace("%i", f"boat{vid}").split())
        p = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        _wait_line(p, "ready", 30)
        procs.append(p)
    try:
        _, err = plant.communicate(timeout=180)
    finally:
        rcs = [stop(p, signal.SIGINT)[0] for p in procs]
    assert plant.returncode == 0 and "lockstep timeouts 0" in err
    assert rcs == [0, 0, 0], "SIGINT (the unit's KillSignal) is a clean stop"
    for vid, ang in ((2, math.pi / 2), (3, -math.pi / 2)):
        m, _ = follower_log_metrics(logs / f"autopilot-{vid}.mcap", vid, 5.0, ang)
        assert m["settle_distance_s"] is not None and m["rms_distance_m"] < 0.5, (vid, m)


def test_uninstall_keeps_data_unless_purged(staged, tmp_path):
    stage, wheels = staged
    copy = tmp_path / "root"
    shutil.copytree(stage, copy, symlinks=True)
    sh = str(ROOT / "deploy" / "onboard" / "install.sh")
    r = subprocess.run([sh, "uninstall", "--prefix", str(copy)], capture_output=True, text=True)
    assert r.returncode == 0
    assert not (copy / "opt/usv-autopilot").exists() and not (copy / "etc/systemd/system/usv-autopilot@.service").exists()
    assert (copy / "etc/usv-autopilot/example.toml").exists() and (copy / "var/lib/usv-autopilot").exists()
    subprocess.run([sh, "uninstall", "--prefix", str(copy), "--purge"], check=True, capture_output=True)
    assert not (copy / "etc/usv-autopilot").exists() and not (copy / "var/log/usv-autopilot").exists()
