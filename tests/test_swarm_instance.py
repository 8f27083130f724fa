"""usv-swarm's instance layout, extra outputs, home and parameter folder, from the vessel files it
writes (gcs_tools/swarm_instance.py; no process started)."""

import math
import socket
import tomllib

import pytest

from autopilot.console_script import PortBusy, UserMistake
from gcs_tools.swarm import parse_args, prepare
from gcs_tools.swarm_instance import Home, InstancePorts, parameter_dir
from plantproc import free_port


def _prepare(tmp_path, *argv):
    a = parse_args(["--zenoh-port", str(free_port()), "--gcs-port", "30000",
                                   "--peer-base-port", "31000", *argv])
    log = tmp_path / "run"
    log.mkdir(parents=True)
    scn, ids, ports = prepare(a, log)
    return scn, ids, ports, {v: tomllib.loads((log / f"vessel-{v}.toml").read_text()) for v in [scn.leader_id] + ids}


def test_instance_offsets_every_port_in_the_documented_layout(tmp_path):
    z = free_port()
    p0, p3 = (InstancePorts.of(i, 14550, z, 15600) for i in (0, 3))
    assert (p3.gcs_port, p3.zenoh_port, p3.peer_port(2)) == (14580, z + 30, 15902)
    assert (p0.gcs_port, p0.peer_port(2)) == (14550, 15602)
    ports = {InstancePorts.of(i, 14550, 7447, 15600).gcs_port for i in range(100)} | \
        {InstancePorts.of(i, 14550, 7447, 15600).peer_port(s) for i in range(100) for s in range(1, 100)}
    assert len(ports) == 100 + 100 * 99, "no two instances share a port"


def test_vessel_files_carry_the_instance_ports_outputs_home_and_param_dir(tmp_path):
    scn, ids, ports, cfg = _prepare(tmp_path, "-I", "2", "--count", "3", "--out", "udp:127.0.0.1:14551",
                                    "--out", "udpout:10.0.0.5:14552", "-L", "-35.3632,149.1652,584,0")
    assert ids == [2, 3, 4] and ports.gcs_port == 30020
    for vid, c in cfg.items():
        eps = c["mavlink"]["endpoints"]
        assert eps[:3] == ["udpout:127.0.0.1:30020", "udpout:127.0.0.1:14551", "udpout:10.0.0.5:14552"], eps
        assert c["zenoh"]["endpoint"] == f"tcp/127.0.0.1:{ports.zenoh_port}"
        assert c["zenoh"]["namespace"] == ports.zenoh_namespace == "usv-i2", "the instance's own key prefix"
        assert c["paths"]["param_file"] == str(tmp_path / "instance-2" / f"params-{vid}.json")
        assert (c["geodesy"]["origin_lat_deg"], c["geodesy"]["origin_lon_deg"]) == (-35.3632, 149.1652)
    assert cfg[2]["mavlink"]["endpoints"][3:] == ["tcpin:127.0.0.1:5781", "udpin:127.0.0.1:31202"]
    # ArduPilot's TCP layout: 5760 + 10 I + sysid - 1, the leader (sysid 1) first
    assert [ports.tcp_port(v) for v in (1, 2, 4, 10, 11)] == [5780, 5781, 5783, 5789, None]
    assert "tcpin:127.0.0.1:5780" in cfg[1]["mavlink"]["endpoints"]
    assert "udpout:127.0.0.1:31204" in cfg[1]["mavlink"]["endpoints"], "the leader sends to each peer port"
    assert abs(scn.leader_path.state(0.0)[2]) < 1e-9, "heading 0: the leader starts northbound"


def test_home_heading_turns_the_scene_rigidly(tmp_path):
    scn0, *_ = _prepare(tmp_path / "a")
    scn1, *_ = _prepare(tmp_path / "b", "-L", "10,20,0,0")
    assert scn1.plant["origin_lat_deg"] == 10.0
    turn = -scn0.leader_path.state(0.0)[2]
    lead0, lead1 = scn0.leader_path.state(0.0), scn1.leader_path.state(0.0)
    for f0, f1 in zip(scn0.followers, scn1.followers):
        d0 = complex(f0.initial.x_m - lead0[0], f0.initial.y_m - lead0[1])
        d1 = complex(f1.initial.x_m - lead1[0], f1.initial.y_m - lead1[1])
        assert abs(d0 * complex(math.cos(turn), math.sin(turn)) - d1) < 1e-9
        assert math.isclose(math.remainder(f1.initial.psi_rad - f0.initial.psi_rad - turn, 2 * math.pi), 0.0, abs_tol=1e-9)


def test_named_homes():
    assert Home.parse("cmac") == Home(-35.363261, 149.165230, 584.0, 353.0)
    assert Home.parse("HORTEN").heading_deg == 90.0


@pytest.mark.parametrize("text", ["59.4", "1,2,3,4,5", "91,0", "a,b", "nan,0", "NOWHERE"])
def test_bad_home_is_a_mistake(text):
    with pytest.raises(UserMistake):
        Home.parse(text)


def test_busy_zenoh_or_peer_port_is_found_before_anything_starts(tmp_path):
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        with pytest.raises(PortBusy, match="zenoh"):
            InstancePorts(30000, s.getsockname()[1], 31000).check_free([2])
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as u:
        u.bind(("127.0.0.1", 0))
        port = u.getsockname()[1]
        with pytest.raises(PortBusy, match="follower 2"):
            InstancePorts(30000, free_port(), port - 2).check_free([2])


def test_parameters_persist_per_instance_and_wipe_resets_them(tmp_path):
    log = tmp_path / "logs" / "20260101-000000"
    d = parameter_dir(log, 1, None, wipe=False)
    assert d == tmp_path / "logs" / "instance-1"
    (d / "params-2.json").write_text('{"FORM_DIST_M": 7.0}')
    assert parameter_dir(log, 1, None, wipe=False) == d and (d / "params-2.json").exists(), "kept between runs"
    assert parameter_dir(log, 0, None, wipe=True) != d and (d / "params-2.json").exists(), "another instance's"
    parameter_dir(log, 1, None, wipe=True)
    assert not (d / "params-2.json").exists(), "-w resets this instance's parameters"


def test_a_taken_tcp_port_is_port_busy_naming_the_vessel():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        ports = InstancePorts.of(0, 14550, 7447, 15600, tcp_base=port - 1)  # sysid 2 on the taken port
        with pytest.raises(PortBusy, match=f"vessel 2's MAVLink TCP port {port} is in use"):
            ports.check_tcp_free([2])


def test_instance_namespaces_hide_one_swarms_keys_from_another_even_when_sessions_meet():
    """usv-swarm -I N puts every process of instance N in zenoh namespace usv-i<N>: a session of
    another instance connected to the same router/peer sees none of its keys (and without a
    namespace one sees them only under the prefix)."""
    import time

    from autopilot.zenoh_link import open_session
    from gcs_tools.swarm_instance import InstancePorts
    from plantproc import free_port

    ns1, ns2 = (InstancePorts.of(i, 14550, 7447, 15600).zenoh_namespace for i in (1, 2))
    assert InstancePorts.of(0, 14550, 7447, 15600).zenoh_namespace is None, "instance 0: the plain keys"
    port = free_port()
    hub = open_session([f"tcp/127.0.0.1:{port}"], None, ns1)
    other = open_session(["tcp/127.0.0.1:0"], [f"tcp/127.0.0.1:{port}"], ns2)
    plain = open_session(["tcp/127.0.0.1:0"], [f"tcp/127.0.0.1:{port}"])
    same = open_session(["tcp/127.0.0.1:0"], [f"tcp/127.0.0.1:{port}"], ns1)
    seen = {"other": [], "plain": [], "same": []}
    subs = [other.declare_subscriber("**", lambda s: seen["other"].append(str(s.key_expr))),
            plain.declare_subscriber("**", lambda s: seen["plain"].append(str(s.key_expr))),
            same.declare_subscriber("usv/*/state", lambda s: seen["same"].append(str(s.key_expr)))]
    try:
        time.sleep(0.5)
        for _ in range(5):
            hub.put("usv/2/state", b"x")
            time.sleep(0.05)
        time.sleep(0.5)
    finally:
        for x in subs:
            x.undeclare()
        for sess in (hub, other, plain, same):
            sess.close()
    assert seen["same"] == ["usv/2/state"] * 5
    assert seen["other"] == [], "another instance sees nothing"
    assert set(seen["plain"]) == {f"{ns1}/usv/2/state"}


def test_a_port_left_in_time_wait_by_the_last_run_is_free_and_a_listener_is_not():
    """Running the main command twice in a row: the first swarm's zenoh port has TIME_WAIT
    connections for a minute; that is not "in use" (zenoh itself listens with SO_REUSEADDR)."""
    import socket

    from autopilot.console_script import PortBusy
    from gcs_tools.swarm_instance import _check_bind

    srv = socket.socket()
    srv.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    srv.bind(("127.0.0.1", 0))
    srv.listen()
    port = srv.getsockname()[1]
    cli = socket.create_connection(("127.0.0.1", port))
    conn, _ = srv.accept()
    with pytest.raises(PortBusy, match=str(port)):
        _check_bind(socket.SOCK_STREAM, port, "zenoh (TCP)")
    conn.close()  # the server side closes first: its end of the connection goes to TIME_WAIT
    cli.close()
    srv.close()
    _check_bind(socket.SOCK_STREAM, port, "zenoh (TCP)")
