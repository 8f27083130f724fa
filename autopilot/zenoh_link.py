"""zenoh session configuration shared by every process: peer mode, explicit TCP endpoints,
multicast scouting off (DESIGN.md, Contracts)."""

from __future__ import annotations

import json


def zenoh_config(listen: list[str], connect: list[str] | None = None):
    import zenoh

    c = zenoh.Config()
    c.insert_json5("mode", '"peer"')
    c.insert_json5("scouting/multicast/enabled", "false")
    c.insert_json5("listen/endpoints", json.dumps(list(listen)))
    if connect:
        c.insert_json5("connect/endpoints", json.dumps(list(connect)))
    return c


def open_session(listen: list[str], connect: list[str] | None = None):
    import zenoh

    return zenoh.open(zenoh_config(listen, connect))
