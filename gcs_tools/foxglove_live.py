"""The live view (``usv-swarm --foxglove [PORT]``): the viewer channels of every vessel served
over the Foxglove WebSocket protocol by the official
Foxglove SDK (``foxglove-sdk``, the ``foxglove`` extra), so Foxglove Studio shows the formation
on a map and in 3D, and the vessels' STATUSTEXTs in a log panel, while it runs: open a connection
to ``ws://127.0.0.1:PORT``. The SDK (0.30) names the subprotocol ``foxglove.sdk.v1``, the same
messages as the older ``foxglove.websocket.v1``, which it refuses: a client of its own (as the
test's) asks for the new name; the Foxglove app does.

Reads (zenoh, connected to the swarm's plant like any peer):
  viz/usv/<id>/{fix,tf,scene,log}   what each autopilot records in its MCAP (autopilot/viz.py),
                                    the same bytes, typed application/protobuf;foxglove.<Schema>
Serves: one channel per topic, named as in the MCAP (usv/<id>/fix ...), in the same published
Foxglove protobuf schemas; the channels of the vessels named at start are advertised at once,
any other vessel's on its first message.

Time: log_time is this bridge's wall clock when a message arrives (ns since the Unix epoch), what
a live viewer's timeline runs on; each message's ``timestamp`` is its sim time, as in the MCAP.
The bridge adds no per-tick work to the vessels: they publish their 10 Hz viewer messages anyway.
"""

from __future__ import annotations

import logging
import threading
import time

from autopilot.msgs import file_descriptor_set
from autopilot.viz import SCHEMA_OF_SUFFIX, topic
from autopilot.zenoh_link import open_session, viz_encoding

DEFAULT_PORT = 8765  # Foxglove's own default
log = logging.getLogger("usv-foxglove")


def require_sdk() -> None:
    """ModuleNotFoundError (one line and exit 2 through console_script.run) without the extra."""
    import foxglove  # noqa: F401


class FoxgloveBridge:
    def __init__(self, zenoh_endpoint: str, port: int, vessel_ids: list[int], host: str = "127.0.0.1",
                 namespace: str | None = None) -> None:
        import foxglove

        self._fg = foxglove
        self._lock = threading.Lock()
        self._channels: dict[str, object] = {}
        self.forwarded = self.dropped = 0  # samples served / refused (unknown topic, wrong type)
        self.server = foxglove.start_server(name="usv-swarm", host=host, port=port)
        self.port = self.server.port
        for vid in vessel_ids:
            for suffix in SCHEMA_OF_SUFFIX:
                self._channel(topic(vid, suffix))
        self.session = open_session(["tcp/127.0.0.1:0"], [zenoh_endpoint], namespace)
        self._sub = self.session.declare_subscriber("viz/usv/*/*", self._on_sample)

    def _channel(self, name: str):
        """(channel, the zenoh encoding its samples must carry), or None for an unknown suffix."""
        with self._lock:
            entry = self._channels.get(name)
            if entry is None:
                cls = SCHEMA_OF_SUFFIX.get(name.rsplit("/", 1)[-1])
                if cls is None:
                    return None
                schema = self._fg.Schema(name=cls.DESCRIPTOR.full_name, encoding="protobuf",
                                         data=file_descriptor_set(cls))
                entry = self._channels[name] = (self._fg.Channel(name, message_encoding="protobuf", schema=schema),
                                                viz_encoding(cls.DESCRIPTOR.full_name))
            return entry

    def _on_sample(self, sample) -> None:
        """zenoh thread: forward the payload as it is, stamped with the wall clock of arrival; a
        sample whose typed envelope is not its channel's schema is dropped and counted."""
        entry = self._channel(str(sample.key_expr)[len("viz/"):])
        if entry is None or sample.encoding != entry[1]:
            self.dropped += 1
            return
        entry[0].log(sample.payload.to_bytes(), log_time=time.time_ns())
        self.forwarded += 1

    def close(self) -> None:
        try:
            self._sub.undeclare()
        except Exception:  # noqa: BLE001 - shutting down anyway
            pass
        self.session.close()
        self.server.stop()
        log.info("foxglove bridge stopped: %d messages served, %d dropped", self.forwarded, self.dropped)
