"""zenoh for every process: the one session configuration (peer mode, explicit TCP endpoints,
multicast scouting off; DESIGN.md, Contracts) and the autopilot's endpoint, ``ZenohLink``.

A swarm that spans hosts (README, "Beyond one machine"): the plant's session runs in router mode
(``usv-plant --zenoh tcp/0.0.0.0:7447 --zenoh-mode router``: zenoh's own router, in process; the
Python package's ``zenoh.open`` with ``mode: "router"``) and every boat's autopilot, a peer,
connects to tcp/<plant-host>:7447."""

from __future__ import annotations

import functools
import json
import logging

from autopilot.console_script import PortBusy, UserMistake


MODES = ("peer", "router")


def zenoh_config(listen: list[str], connect: list[str] | None = None, namespace: str | None = None,
                 mode: str = "peer"):
    """namespace: zenoh's session namespace, a prefix on every key on the wire (``usv-i3/usv/2/state``)
    that the session's own code never sees; one swarm instance's processes share it, so another
    instance's keys are invisible to them even when the sessions meet. mode: "peer" (every process
    by default) or "router" (the plant host's session of a swarm across hosts: it routes between
    the boats that connect to it)."""
    import zenoh

    if mode not in MODES:
        raise ValueError(f"zenoh mode {mode!r} is not one of {', '.join(MODES)}")
    c = zenoh.Config()
    if namespace:
        c.insert_json5("namespace", json.dumps(namespace))
    c.insert_json5("mode", json.dumps(mode))
    c.insert_json5("scouting/multicast/enabled", "false")
    c.insert_json5("listen/endpoints", json.dumps(list(listen)))
    if connect:
        c.insert_json5("connect/endpoints", json.dumps(list(connect)))
    return c


@functools.cache
def payload_encoding(message: str):
    """The typed envelope of every usv payload (issue 13): the zenoh encoding
    ``application/protobuf;usv.v<SCHEMA_VERSION>.<Message>`` is declared on each publisher (no
    per-message cost) and checked by every reader before it decodes, so a message of another type
    on a key (an ActuatorCommand on usv/<id>/state parses as a VesselState: protobuf is lenient)
    is rejected as wrong_type, never taken for what the key promises."""
    from autopilot.msgs import SCHEMA_VERSION

    return viz_encoding(f"usv.v{SCHEMA_VERSION}.{message}")


@functools.cache
@functools.cache
def viz_encoding(schema: str):
    """The typed envelope application/protobuf;<schema>: the viewer channels' (foxglove.LocationFix
    ...) and, through payload_encoding, every usv payload's."""
    import zenoh

    return zenoh.Encoding.APPLICATION_PROTOBUF.with_schema(schema)


def open_session(listen: list[str], connect: list[str] | None = None, namespace: str | None = None,
                 mode: str = "peer"):
    """A zenoh session; a listen endpoint already taken (another instance running) is PortBusy,
    an endpoint that is not <protocol>/<address> a UserMistake naming it, one this host has no
    such address for (a router on another host's address) a UserMistake too."""
    import zenoh

    try:
        return zenoh.open(zenoh_config(listen, connect, namespace, mode))
    except zenoh.ZError as exc:
        if "Address already in use" in str(exc):
            raise PortBusy(f"zenoh cannot listen on {', '.join(listen)}: address already in use "
                           "(another swarm or plant on this port? usv-swarm -I N offsets every port)") from exc
        if "Cannot assign requested address" in str(exc):
            raise UserMistake(f"zenoh cannot listen on {', '.join(listen)}: no such address on this host") from exc
        if "Endpoints must be of the form" in str(exc):
            raise UserMistake(f"zenoh endpoint not like tcp/HOST:PORT: {', '.join([*listen, *(connect or [])])}") \
                from exc
        raise


def close_session(session) -> None:
    """Close a zenoh session while shutting down: a close that times out (50 vessels' sessions
    closing at once on 2 cores: zenoh's own close timeout) is a warning, not a failed exit; the
    caller has closed its MCAP before."""
    import zenoh

    try:
        session.close()
    except zenoh.ZError as exc:
        logging.getLogger("usv").warning("zenoh session close: %s", exc)


def undeclare_all(objs) -> None:
    """Undeclare subscribers, publishers and tokens while shutting down: a failure changes nothing."""
    for obj in objs:
        try:
            obj.undeclare()
        except Exception:  # noqa: BLE001 - shutting down anyway
            pass


STATE_RING = 64  # own-state samples kept between two pulls (pull_state): 64 periods of a 50 Hz plant


class ZenohLink:
    """One vessel's zenoh endpoint (DESIGN.md, Contracts):

    Reads:  usv/<id>/state    own VesselState samples -> ``on_state(sample)`` (zenoh thread, or
                              the caller's at ``pull_state()``; the reader checks the typed
                              envelope, ``payload_encoding``)
    Writes: usv/<id>/cmd      ActuatorCommand payloads (``publish_cmd``)
            usv/<id>/status   ControllerStatus payloads (``publish_status``)
            liveliness usv/<id>/alive/<liveliness>  ("autopilot": the lockstep plant waits for it)
            viz/usv/<id>/{fix,tf,scene,log}  the viewer channels (viz.py; ``publish_viz``), for a
                              live viewer bridge (gcs_tools/foxglove_live.py); 10 Hz + each STATUSTEXT
    Watches: liveliness usv/<id>/alive/plant -> ``on_plant("alive" | "gone")`` (zenoh thread):
            the plant that simulates this hull appeared or went away (killed, stopped, network
            gone); usv/<id>/plant/stopped -> ``on_plant("stopped")``: it is a clean stop
    """

    def __init__(self, sysid: int, endpoint: str, liveliness: str, on_state, on_plant=None,
                 namespace: str | None = None, pull_state: bool = False) -> None:
        import zenoh

        self.session = open_session(["tcp/127.0.0.1:0"], [endpoint], namespace)
        self._on_state = on_state  # pull_state: the samples wait in a ring until pull_state() hands them over
        self._state_sub = self.session.declare_subscriber(
            f"usv/{sysid}/state", zenoh.handlers.RingChannel(STATE_RING) if pull_state else on_state)
        self.pull_state = self._pull if pull_state else None
        self._plant_subs = []
        if on_plant is not None:
            alive = zenoh.SampleKind.PUT
            self._plant_subs = [
                self.session.declare_subscriber(f"usv/{sysid}/plant/stopped", lambda _s: on_plant("stopped")),
                self.session.liveliness().declare_subscriber(
                    f"usv/{sysid}/alive/plant", lambda s: on_plant("alive" if s.kind == alive else "gone"),
                    history=True)]
        self._cmd_pub = self.session.declare_publisher(f"usv/{sysid}/cmd", encoding=payload_encoding("ActuatorCommand"))
        self._status_pub = self.session.declare_publisher(f"usv/{sysid}/status",
                                                          encoding=payload_encoding("ControllerStatus"))
        self._token = self.session.liveliness().declare_token(f"usv/{sysid}/alive/{liveliness}")
        self._viz_pubs: dict[str, object] = {}

    def _pull(self) -> None:
        """The own-state samples waiting since the last pull, oldest first, to ``on_state`` in
        this thread (host_many.py's loop thread, before the vessel's tick: no zenoh thread then
        takes the GIL from the loops). More than STATE_RING between two pulls (a flood of the
        key): the oldest are dropped unread."""
        while (sample := self._state_sub.try_recv()) is not None:
            self._on_state(sample)

    def publish_cmd(self, payload: bytes) -> None:
        self._cmd_pub.put(payload)

    def publish_status(self, payload: bytes) -> None:
        self._status_pub.put(payload)

    def publish_viz(self, topic: str, payload: bytes, schema: str) -> None:
        """``schema``: the message's full name (foxglove.LocationFix ...), the publisher's encoding
        application/protobuf;<schema>, as the usv payloads' typed envelope."""
        pub = self._viz_pubs.get(topic)
        if pub is None:
            pub = self._viz_pubs[topic] = self.session.declare_publisher(f"viz/{topic}", encoding=viz_encoding(schema))
        pub.put(payload)

    def close(self) -> None:
        undeclare_all((self._state_sub, *self._plant_subs, self._token))
        close_session(self.session)
