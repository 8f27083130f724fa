"""What a SITL user tries first on every console script: --version, global options after the
subcommand, and a user's mistake told in one line with exit code 2, never a traceback."""

import os
import socket
import subprocess
import tomllib

import pytest

from conftest import ROOT, cli
from plantproc import free_port

SCRIPTS = sorted(tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["scripts"])


def _run(*argv, **kw):
    return subprocess.run([cli(argv[0]), *argv[1:]], capture_output=True, text=True, timeout=60, **kw)


def _one_line_mistake(p, *words, after_progress=False):
    """Exit 2 and one line on stderr (after_progress: one line after usv-sim's progress lines)."""
    assert p.returncode == 2, (p.returncode, p.stderr)
    lines = p.stderr.strip().splitlines()
    if after_progress:
        lines = [l for l in lines if not l.endswith("%")]
    assert "Traceback" not in p.stderr and len(lines) == 1, p.stderr
    for w in words:
        assert w in lines[0], p.stderr


@pytest.mark.parametrize("script", SCRIPTS)
def test_every_console_script_has_version(script):
    from importlib.metadata import version

    p = _run(script, "--version")
    assert p.returncode == 0 and p.stdout.strip() == f"{script} {version('usv-formation-autopilot')}", p


def test_gcs_global_options_after_the_subcommand():
    port = free_port()
    p = _run("usv-gcs", "status", "--port", str(port), "--once", "--listen", "0.3")
    assert p.returncode == 1 and f"no vehicle heard on UDP port {port}" in p.stderr, p.stderr
    before = _run("usv-gcs", "--port", str(port), "status", "--once", "--listen", "0.3")
    assert before.returncode == 1 and f"UDP port {port}" in before.stderr, "still accepted before it"


def test_gcs_busy_port_is_one_line():
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
        p = _run("usv-gcs", "status", "--port", str(port), "--once")
    _one_line_mistake(p, "cannot listen on UDP", str(port))


def test_plant_busy_zenoh_port_is_one_line():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        p = _run("usv-plant", "--scenario", "paper-line", "--zenoh", f"tcp/127.0.0.1:{s.getsockname()[1]}")
    _one_line_mistake(p, "address already in use", "-I")


def test_missing_files_are_one_line(tmp_path):
    _one_line_mistake(_run("usv-sim", "run", str(tmp_path / "nope.toml"), "--out", str(tmp_path / "o")), "not found")
    _one_line_mistake(_run("usv-plant", "--scenario", str(tmp_path / "nope.toml")), "not found")
    _one_line_mistake(_run("usv-autopilot", "--config", str(tmp_path / "nope.toml")), "nope.toml")
    _one_line_mistake(_run("usv-swarm", "--scenario", str(tmp_path / "nope.toml"), "--log-dir", str(tmp_path / "r")),
                      "not found")


def test_output_into_a_closed_pipe_is_one_line():
    """`usv-sim params | head -1`: the reader is gone before the table is written."""
    r, w = os.pipe()
    os.close(r)
    try:
        p = subprocess.run([cli("usv-sim"), "params"], stdout=w, stderr=subprocess.PIPE, text=True, timeout=60)
    finally:
        os.close(w)
    _one_line_mistake(p, "broken pipe")


@pytest.mark.parametrize("flag, value, words", [("--out", "tcpin:0.0.0.0:5760", ["--out"]),
                                                ("-L", "59.4,banana", ["-L/--home"]),
                                                ("-I", "100", ["-I/--instance"])])
def test_swarm_bad_flags_are_one_line(tmp_path, flag, value, words):
    p = _run("usv-swarm", flag, value, "--log-dir", str(tmp_path / "r"), "--lockstep", "--duration", "1")
    _one_line_mistake(p, *words)
    assert not (tmp_path / "r").exists(), "nothing was started or written"


def test_a_missing_optional_extra_is_one_line_naming_it(tmp_path):
    """Figures need matplotlib (the sim extra), which the main command does not install: hide it."""
    stub = tmp_path / "no-extras" / "matplotlib"
    stub.mkdir(parents=True)
    (stub / "__init__.py").write_text('raise ModuleNotFoundError("No module named \'matplotlib\'", name="matplotlib")\n')
    env = dict(os.environ, PYTHONPATH=str(stub.parent))
    p = _run("usv-sim", "run", "paper-circle", "--preset", "practical", "--set", "duration_s=1",
             "--out", str(tmp_path / "o"), env=env)
    _one_line_mistake(p, "matplotlib", "deploy/bootstrap.sh sim", after_progress=True)


def test_swarm_on_a_busy_instance_stops_before_starting_anything(tmp_path):
    """The issue's first finding: a second swarm on the same ports joined the first one's plant."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        zport = s.getsockname()[1]
        p = _run("usv-swarm", "--zenoh-port", str(zport), "--log-dir", str(tmp_path / "r"), "--lockstep",
                 "--duration", "1")
    _one_line_mistake(p, f"zenoh (TCP) port {zport} is in use", "-I N")
    assert not (tmp_path / "r").exists() and "ready" not in p.stdout


@pytest.mark.parametrize("argv, words", [
    (["usv-plant", "--scenario", "paper-line", "--zenoh", "garbage", "--duration", "1"], ["zenoh endpoint", "garbage"]),
    (["usv-plant", "--scenario", "paper-line", "--wait-autopilots", "-3"], ["--wait-autopilots", "-3"]),
    (["usv-plant", "--scenario", "paper-line", "--speedup", "nan"], ["--speedup", "nan"]),
    (["usv-plant", "--scenario", "paper-line", "--log-level", "loud"], ["--log-level"]),
    (["usv-sim", "robustness", "--poses", "-5", "--out", "{tmp}/r"], ["--poses", "-5"]),
    (["usv-sim", "run", "paper-line", "--out", "/proc/usv-nope"], ["/proc/usv-nope"]),
    (["usv-swarm", "-n", "0", "--log-dir", "{tmp}/s"], ["--count", "'0'"]),
    (["usv-swarm", "--speedup", "inf", "--log-dir", "{tmp}/s"], ["--speedup", "inf"]),
])
def test_bad_numbers_and_endpoints_are_one_line_naming_the_field(tmp_path, argv, words):
    """Issue 13: one validation path, every bad field -> exit 2 and one line naming it, nothing run."""
    p = _run(argv[0], *[a.replace("{tmp}", str(tmp_path)) for a in argv[1:]])
    _one_line_mistake(p, *words)
    assert not (tmp_path / "r").exists() and not (tmp_path / "s").exists(), "nothing was started or written"
