"""The MCAP files of a run, read even when their writer was killed.

Naming (autopilot/recorder.py): every process start writes a new file; the first in a log
directory is ``<stem>.mcap`` (``autopilot-<sysid>.mcap``, ``plant.mcap``), a restart
``<stem>-r<N>.mcap`` with N = 1, 2, ...; ``autopilot_files`` groups them per sysid, in start
order.

Reading: a process killed with SIGKILL leaves no summary, index or footer, and its last chunk
may be torn; mcap's ``make_reader`` then fails (it seeks to the footer). ``McapLog`` reads the
data section linearly instead (mcap's ``StreamReader``, no index needed), keeps every record up
to the first one that cannot be read, and says whether the file was complete. Metadata records
with the same name: the last one wins (a process writes its parameters at start and again,
final, at close).
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Iterator

AUTOPILOT_FILE = re.compile(r"autopilot-(\d+)(?:-r(\d+))?\.mcap")


def autopilot_files(log_dir: str | Path) -> dict[int, list[Path]]:
    """sysid -> its autopilot MCAP files, the first start first."""
    found: dict[int, list[tuple[int, Path]]] = {}
    for p in Path(log_dir).glob("autopilot-*.mcap"):
        m = AUTOPILOT_FILE.fullmatch(p.name)
        if m:
            found.setdefault(int(m.group(1)), []).append((int(m.group(2) or 0), p))
    return {sysid: [p for _, p in sorted(files)] for sysid, files in sorted(found.items())}


class McapLog:
    """One MCAP file, read front to back. ``messages()`` yields (schema name, topic, message) in
    file order; after it has run, ``metadata`` holds every metadata record by name and
    ``complete`` whether the file ended with its footer (False: the writer died, the records
    after the last readable one were lost)."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.metadata: dict[str, dict[str, str]] = {}
        self.complete = False
        self.error = ""  # why reading stopped early, when it did

    def messages(self, topics: set[str] | None = None) -> Iterator[tuple[str, str, object]]:
        from mcap.records import Channel, Footer, Message, Metadata, Schema
        from mcap.stream_reader import StreamReader

        schemas: dict[int, str] = {}
        channels: dict[int, tuple[str, str]] = {}
        with open(self.path, "rb") as f:
            records = StreamReader(f, record_size_limit=1 << 30).records
            while True:
                try:
                    rec = next(records)
                except StopIteration:
                    return
                except Exception as exc:  # noqa: BLE001 - a torn tail raises from mcap, struct or zstd alike
                    self.error = f"{type(exc).__name__}: {exc}" if str(exc) else type(exc).__name__
                    return
                if isinstance(rec, Message):
                    schema, topic = channels.get(rec.channel_id, ("", ""))
                    if topics is None or topic in topics:
                        yield schema, topic, rec
                elif isinstance(rec, Channel):
                    channels[rec.id] = (schemas.get(rec.schema_id, ""), rec.topic)
                elif isinstance(rec, Schema):
                    schemas[rec.id] = rec.name
                elif isinstance(rec, Metadata):
                    self.metadata[rec.name] = dict(rec.metadata)
                elif isinstance(rec, Footer):
                    self.complete = True

    def read_all(self, topics: set[str] | None = None) -> list[tuple[str, str, object]]:
        return list(self.messages(topics))
