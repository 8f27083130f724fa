"""One swarm instance's place on the machine (usv-swarm -I N, -L, --out, -w): its ports, where its
parameters persist, its home, and the extra MAVLink outputs; a busy port is found before anything
starts.

Port layout of instance I (ArduPilot's sim_vehicle.py adds 10 per instance; the bases are the
--gcs-port, --zenoh-port and --peer-base-port values, instance 0's ports):

    GCS      udpout to gcs_base + 10 I                 14550, 14560, 14570, ...
    zenoh    the plant listens on TCP zenoh_base + 10 I  7447, 7457, 7467, ...
    peers    follower <sysid> listens (UDP) for the leader on peer_base + 100 I + sysid
                                                        15602.., 15702.., ... (sysid < 100)
    live     --foxglove PORT: the Foxglove WebSocket server on TCP PORT + 10 I
                                                        8765, 8775, 8785, ... (the default PORT)
    TCP      vessel <sysid> serves MAVLink (one client at a time) on TCP tcp_base + 10 I + sysid - 1,
             as ArduPilot SITL's 5760 + 10 I: 5760 (sysid 1), 5761, ...; 5770, ... for I = 1.
             Ten ports per instance, so only sysids 1 ... 10 have one (TCP_VESSELS)

so that instances 0 ... 99 never share a port (GCS ports stay below 15600, zenoh ports below 8500).
Nothing else crosses between instances: zenoh runs with multicast scouting off and explicit
endpoints only (autopilot/zenoh_link.py), so a session only meets the peers it connects to.
"""

from __future__ import annotations

import math
import socket
from dataclasses import dataclass
from pathlib import Path

from autopilot.console_script import PortBusy, UserMistake

MAX_INSTANCE = 99
GCS_STEP, ZENOH_STEP, PEER_STEP, LIVE_STEP = 10, 10, 100, 10
FOXGLOVE_PORT = 8765  # instance 0's live view (Foxglove's own default port)
TCP_PORT, TCP_STEP, TCP_VESSELS = 5760, 10, 10  # instance 0's first TCP server (ArduPilot's), per instance, per swarm
OUT_SCHEMES = ("udpout:", "udp:")
# -L NAME: lat, lon, alt, heading (deg, m, deg from north); CMAC as in ArduPilot's locations.txt,
# HORTEN the origin of the built-in scenarios (Oslofjord, off Horten)
NAMED_HOMES = {"CMAC": "-35.363261,149.165230,584,353", "HORTEN": "59.4370,10.4790,0,90"}


@dataclass(frozen=True)
class InstancePorts:
    gcs_port: int
    zenoh_port: int
    peer_base_port: int  # follower <sysid> listens on peer_base_port + sysid
    tcp_first_port: int = TCP_PORT  # sysid 1's TCP server; sysid s on tcp_first_port + s - 1
    zenoh_namespace: str | None = None  # instance N > 0: usv-i<N>, a prefix on every zenoh key

    @classmethod
    def of(cls, instance: int, gcs_base: int, zenoh_base: int, peer_base: int, tcp_base: int = TCP_PORT) -> InstancePorts:
        if not 0 <= instance <= MAX_INSTANCE:
            raise UserMistake(f"-I/--instance must be 0 ... {MAX_INSTANCE}, not {instance}")
        return cls(gcs_base + GCS_STEP * instance, zenoh_base + ZENOH_STEP * instance,
                   peer_base + PEER_STEP * instance, tcp_base + TCP_STEP * instance,
                   f"usv-i{instance}" if instance else None)

    def peer_port(self, sysid: int) -> int:
        return self.peer_base_port + sysid

    def tcp_port(self, sysid: int) -> int | None:
        """Vessel <sysid>'s MAVLink TCP server, None beyond the instance's ten."""
        return self.tcp_first_port + sysid - 1 if 1 <= sysid <= TCP_VESSELS else None

    def tcp_endpoints(self, sysid: int) -> list[str]:
        """The vessel file's endpoint for its TCP server (none beyond the instance's ten)."""
        port = self.tcp_port(sysid)
        return [] if port is None else [f"tcpin:127.0.0.1:{port}"]

    def check_tcp_free(self, sysids: list[int]) -> None:
        for sid in sysids:
            if self.tcp_port(sid) is not None:
                _check_bind(socket.SOCK_STREAM, self.tcp_port(sid), f"vessel {sid}'s MAVLink TCP")

    def check_free(self, sysids: list[int]) -> None:
        """PortBusy if the plant's zenoh port (TCP) or a follower's peer port (UDP) is taken. The
        GCS port is not checked: a ground station listening there is what it is for."""
        _check_bind(socket.SOCK_STREAM, self.zenoh_port, "zenoh (TCP)")
        for sid in sysids:
            _check_bind(socket.SOCK_DGRAM, self.peer_port(sid), f"follower {sid}'s peer (UDP)")


def live_view_port(instance: int, base: int) -> int:
    """The live view's TCP port of this instance, checked free (PortBusy otherwise)."""
    port = base + LIVE_STEP * instance
    _check_bind(socket.SOCK_STREAM, port, "live view (Foxglove WebSocket, TCP)")
    return port


def _check_bind(kind: int, port: int, what: str) -> None:
    if not 0 < port < 65536:
        raise UserMistake(f"{what} port {port} is out of range")
    with socket.socket(socket.AF_INET, kind) as s:
        if kind == socket.SOCK_STREAM:
            # as zenoh's and pymavlink's listeners do: the TIME_WAIT connections a swarm that just
            # ended leaves on its ports are no obstacle (a live listener still is)
            s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind(("127.0.0.1", port))
        except OSError as exc:
            raise PortBusy(f"{what} port {port} is in use ({exc.strerror}): another swarm? "
                           "-I N moves every port of this one") from None


def parameter_dir(log_dir: Path, instance: int, state_dir: str | None, wipe: bool) -> Path:
    """Where the vessels of this instance keep their parameters between runs (ArduPilot's
    eeprom.bin): --state-dir, else instance-<I>/ next to the run's log folder (logs/instance-0/
    for the default logs/<time>/). --wipe empties it first."""
    d = Path(state_dir) if state_dir else log_dir.parent / f"instance-{instance}"
    if wipe and d.exists():
        for f in d.glob("params-*.json"):
            f.unlink()
    d.mkdir(parents=True, exist_ok=True)
    return d.resolve()


@dataclass(frozen=True)
class Home:
    lat_deg: float
    lon_deg: float
    alt_m: float = 0.0  # accepted for sim_vehicle.py's format; the vessels are on the surface
    heading_deg: float | None = None

    @classmethod
    def parse(cls, text: str) -> Home:
        """``lat,lon[,alt,heading]`` in degrees, metres, degrees from north, or a NAMED_HOMES name."""
        try:
            parts = [float(p) for p in NAMED_HOMES.get(text.upper(), text).split(",")]
        except ValueError:
            parts = []
        if len(parts) not in (2, 3, 4) or not all(math.isfinite(p) for p in parts):
            raise UserMistake(f"-L/--home wants lat,lon[,alt,heading] in degrees or one of "
                              f"{', '.join(NAMED_HOMES)}, not {text!r}")
        if not (-89.0 <= parts[0] <= 89.0 and -180.0 <= parts[1] <= 180.0):
            raise UserMistake(f"-L/--home: latitude within +-89 and longitude within +-180, not {text!r}")
        return cls(*parts[:3], heading_deg=parts[3] if len(parts) == 4 else None)

    def apply(self, doc: dict) -> None:
        """Put the scenario document there: the local frame's origin at lat, lon; with a heading,
        the whole scene turned rigidly about the leader's start so its initial heading is that."""
        doc["plant"]["origin_lat_deg"], doc["plant"]["origin_lon_deg"] = self.lat_deg, self.lon_deg
        if self.heading_deg is None:
            return
        lead = doc["leader"]
        turn = math.radians(self.heading_deg) - float(lead["psi_rad"])
        x0, y0 = float(lead["x_m"]), float(lead["y_m"])

        def rotate(x: float, y: float) -> tuple[float, float]:
            dx, dy = x - x0, y - y0
            return x0 + dx * math.cos(turn) - dy * math.sin(turn), y0 + dx * math.sin(turn) + dy * math.cos(turn)

        lead["psi_rad"] = math.remainder(float(lead["psi_rad"]) + turn, 2 * math.pi)
        if "points" in lead:
            lead["points"] = [list(rotate(*p)) for p in lead["points"]]
        for f in doc["followers"]:
            f["x_m"], f["y_m"] = rotate(f["x_m"], f["y_m"])
            f["psi_rad"] = math.remainder(float(f["psi_rad"]) + turn, 2 * math.pi)


def extra_outputs(urls: list[str]) -> list[str]:
    """--out URLs as vessel endpoints. ``udp:HOST:PORT`` is an output, as in MAVProxy and
    sim_vehicle.py (pymavlink would read it as a listening port): it becomes udpout:HOST:PORT."""
    out = []
    for u in urls:
        if not u.startswith(OUT_SCHEMES) or u.count(":") != 2:
            raise UserMistake(f"--out wants udp:HOST:PORT or udpout:HOST:PORT, not {u!r}")
        out.append("udpout:" + u[len("udp:"):] if u.startswith("udp:") else u)
    return out

