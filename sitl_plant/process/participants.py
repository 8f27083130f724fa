"""Who takes part in the plant's lockstep: the live autopilots of its dynamic vessels
(liveliness ``usv/<id>/alive/autopilot``) and the live relays of its kinematic vessels
(``usv/<id>/alive/virtual-leader``), followed from zenoh's liveliness with history.
"""

from __future__ import annotations

import logging
import threading

log = logging.getLogger("usv-plant")


def vessel_id_of(key: str) -> int | None:
    """The <id> of a ``usv/<id>/...`` key, or None."""
    parts = key.split("/")
    try:
        return int(parts[1]) if len(parts) >= 3 and parts[0] == "usv" else None
    except ValueError:
        return None


class Participants:
    def __init__(self, session, dynamic_ids: list[int], kinematic_ids: list[int], wake: threading.Event) -> None:
        self._dynamic = list(dynamic_ids)
        self._kinematic = list(kinematic_ids)
        self._wake = wake  # set on every change, so a lockstep wait re-checks
        self._lock = threading.Lock()
        self._autopilots: set[int] = set()
        self._relays: set[int] = set()
        lv = session.liveliness()
        self._subs = [
            lv.declare_subscriber("usv/*/alive/autopilot", lambda s: self._on(s, self._autopilots, "autopilot"),
                                  history=True),
            lv.declare_subscriber("usv/*/alive/virtual-leader", lambda s: self._on(s, self._relays, "relay"),
                                  history=True),
        ]

    def _on(self, sample, live: set[int], what: str) -> None:
        import zenoh

        vid = vessel_id_of(str(sample.key_expr))
        if vid is None or (live is self._relays and vid not in self._kinematic):
            return
        put = sample.kind == zenoh.SampleKind.PUT
        with self._lock:
            (live.add if put else live.discard)(vid)
        log.info("%s %s %s", what, vid, "alive" if put else "gone")
        self._wake.set()

    def live_autopilots(self) -> list[int]:
        with self._lock:
            return [vid for vid in self._dynamic if vid in self._autopilots]

    def missing_relays(self) -> list[int]:
        """The kinematic vessels with no live relay."""
        with self._lock:
            return [vid for vid in self._kinematic if vid not in self._relays]

    def lockstep_members(self) -> list[int]:
        """Everyone whose answer a lockstep tick waits for."""
        with self._lock:
            return [vid for vid in self._dynamic if vid in self._autopilots] + \
                   [vid for vid in self._kinematic if vid in self._relays]

    def close(self) -> None:
        for sub in self._subs:
            try:
                sub.undeclare()
            except Exception:  # noqa: BLE001 - shutting down anyway
                pass
