"""Helpers to run the real plant process and scripted publishers in tests (real zenoh on
loopback, real MCAP files)."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

from conftest import cli

HELPERS = Path(__file__).resolve().parent / "helpers"


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def tcp_base_port() -> int:
    """A swarm's --tcp-port for a test (its vessels' MAVLink TCP servers on base + sysid - 1, + 10 I):
    per test process, below the ephemeral range, never ArduPilot's 5760 a user's swarm may hold."""
    return 10000 + (os.getpid() % 900) * 10


def _wait_line(proc: subprocess.Popen, word: str, timeout_s: float, stream: str = "stdout") -> None:
    """Read proc's stdout (or stderr) until a line holds word; the lines read are consumed."""
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        line = getattr(proc, stream).readline()
        if word in line:
            return
        if not line and proc.poll() is not None:
            raise RuntimeError(f"process exited with {proc.returncode} before saying {word!r}: {proc.stderr.read()[-2000:]}")
    raise TimeoutError(f"no {word!r} within {timeout_s} s")


def start_plant(port: int, *args: str, ready: bool = True) -> subprocess.Popen:
    p = subprocess.Popen([cli("usv-plant"), "--zenoh", f"tcp/127.0.0.1:{port}", *args],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if ready:
        _wait_line(p, "ready", 30)
    return p


def start_publisher(port: int, vessel_id: int, *args: str) -> subprocess.Popen:
    p = subprocess.Popen([sys.executable, str(HELPERS / "cmd_publisher.py"), "--connect", f"tcp/127.0.0.1:{port}",
                          "--id", str(vessel_id), *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    _wait_line(p, "ready", 30)
    return p


def stop(proc: subprocess.Popen, sig=signal.SIGINT, timeout_s: float = 20) -> tuple[int, str]:
    if proc.poll() is None:
        os.kill(proc.pid, sig)
    try:
        _, err = proc.communicate(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        proc.kill()
        _, err = proc.communicate()
        raise
    return proc.returncode, err


def read_mcap(path) -> tuple[list, object]:
    """[(topic, publish_time, data)] in file order, and the summary (None if no index)."""
    from mcap.reader import make_reader

    with open(path, "rb") as f:
        r = make_reader(f)
        summary = r.get_summary()
        msgs = [(ch.topic, m.publish_time, m.data) for _, ch, m in r.iter_messages()]
    return msgs, summary


def zenoh_session(port: int):
    from autopilot.zenoh_link import open_session

    return open_session(["tcp/127.0.0.1:0"], [f"tcp/127.0.0.1:{port}"])
