"""MCAP recorder: protobuf channels with embedded schemas, one message per loop per channel.

log_time = wall clock, publish_time = sim time (both ns). Chunks are closed and the file
flushed at least every ``flush_interval_s`` of wall time, so a ``kill -9`` loses at most that
much; ``close()`` writes the summary and index (SIGINT/SIGTERM paths must call it).

Recording never stops control (DESIGN.md): an OSError from the disk (full, read-only, gone)
in ``write``, ``add_metadata`` or ``close`` is not raised; the recorder stops recording for the
rest of the run, keeps the reason in ``failed``, reports it once through ``on_fail`` (the
vehicle's STATUSTEXT) and ``closed`` turns True (SYS_STATUS: LOGGING unhealthy). What was
flushed before stays readable (gcs_tools/mcap_files.py reads a file without its index).

Flushed is not on the disk: the page cache survives a killed process, not a disk that fails or
a power cut (ext4 writes dirty data back after up to 30 s; a disk remounted read-only by the
kernel kept a 0-byte MCAP of a 20 s run). So a thread of its own fdatasyncs the file every
``sync_interval_s`` after a flush (on a dup of its descriptor, so closing the file never races
it, and never in the loop's thread: a slow disk blocks that thread, not control); at most about
flush + sync interval of log is lost whatever fails. A failed sync ends recording as a failed
write does, at the loop's next write.

A new file per process start: an existing file is never truncated. ``path`` names the first
start's file; when it exists (the process restarted, or was killed and started again) the
recorder writes ``<stem>-r<N>.mcap`` with the first free N = 1, 2, ... instead, created
exclusively; ``self.path`` is the file actually written (gcs_tools/mcap_files.py reads them back
per vessel, in start order).

Cost: every tick writes several messages (the autopilot 4, the plant 3 per vessel per physics
tick), so ``_FastWriter`` packs each Message record in one struct call instead of mcap's
per-field writes, and each chunk's message index in one call (the same bytes,
tests/test_recorder_fast.py; 22 -> 6 us a message measured on the shared 2-core box). The plant
records a physics tick's messages with one ``write_many`` (one instant: times, statistics and
the chunk check once): 151 messages (50 hulls) 1.50 -> 0.79 ms, 7 (2 hulls) 82 -> 51 us.
"""

from __future__ import annotations

import logging
import os
import struct
import threading
import time
from itertools import chain
from pathlib import Path
from typing import Callable

from mcap.opcode import Opcode
from mcap.records import MessageIndex
from mcap.writer import CompressionType, Writer

from autopilot.msgs import file_descriptor_set

log = logging.getLogger("usv-recorder")
_MESSAGE = struct.Struct("<BQHIQQ")  # opcode, record length, channel id, sequence, log time, publish time
_MESSAGE_FIXED = 22  # bytes of a Message record after its length field, before the data
_INDEX_HEAD = struct.Struct("<BQHI")  # opcode, record length, channel id, records length


class _PackedIndex(MessageIndex):
    """A chunk's message index of one channel, written with its (log time, offset) pairs in one
    struct call: mcap's ``MessageIndex.write`` makes two ``write8`` calls per message, which at
    every chunk's end cost as much as adding the messages did. The same bytes."""

    def write(self, stream) -> None:
        n = len(self.records)
        stream.write(_INDEX_HEAD.pack(Opcode.MESSAGE_INDEX, 6 + 16 * n, self.channel_id, 16 * n))
        stream.write(struct.pack(f"<{2 * n}Q", *chain.from_iterable(self.records)))


class _FastWriter(Writer):
    """mcap's Writer whose ``add_message`` into a chunk packs the Message record in one call.

    It does what mcap 1.x's ``Writer.add_message`` + ``ChunkBuilder.add_message`` +
    ``Message.write`` do (statistics, the chunk's time range and message index, the record,
    the chunk-size check), with the same bytes, and its message indexes are ``_PackedIndex``;
    it reaches into the Writer's private chunk builder, so when an mcap release renames those
    the public path is used instead."""

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        parts = [getattr(self, f"_Writer__{n}", None) for n in ("chunk_builder", "statistics", "maybe_finalize_chunk")]
        self._fast = parts if None not in parts and hasattr(parts[0], "record_writer") else None

    def add_message(self, channel_id: int, log_time: int, data: bytes, publish_time: int, sequence: int = 0):
        self.add_messages([channel_id], log_time, [data], publish_time, [sequence])

    def add_messages(self, channel_ids: list[int], log_time: int, datas: list[bytes], publish_time: int,
                     sequences: list[int]) -> None:
        """Messages of one instant (one log and publish time), as that many ``add_message`` calls
        would add them, in one call: the records packed and joined, the statistics, the chunk's
        time range and the chunk-size check once. The chunk may end after the batch instead of
        inside it; the messages, their order, indexes and statistics are the same."""
        if self._fast is None:
            for ch, data, seq in zip(channel_ids, datas, sequences):
                super().add_message(ch, log_time, data, publish_time, seq)
            return
        cb, stats, finalize = self._fast
        if stats.message_count == 0 or log_time < stats.message_start_time:
            stats.message_start_time = log_time
        stats.message_end_time = max(log_time, stats.message_end_time)
        if cb.num_messages == 0 or log_time < cb.message_start_time:
            cb.message_start_time = log_time
        cb.message_end_time = max(cb.message_end_time, log_time)
        buf, indices, counts, pack = cb.record_writer._buffer, cb.message_indices, stats.channel_message_counts, _MESSAGE.pack
        offset, parts = buf.tell(), []
        for ch, data, seq in zip(channel_ids, datas, sequences):
            index = indices.get(ch)
            if index is None:
                index = indices[ch] = _PackedIndex(channel_id=ch, records=[])
            index.records.append((log_time, offset))
            counts[ch] += 1
            parts += (pack(Opcode.MESSAGE, _MESSAGE_FIXED + len(data), ch, seq, log_time, publish_time), data)
            offset += _MESSAGE.size + len(data)
        stats.message_count += len(datas)
        cb.num_messages += len(datas)
        buf.write(b"".join(parts))
        finalize()


def _create_new(path: Path):
    """(path, file) of a file that did not exist: ``path``, else ``<stem>-r<N><suffix>``."""
    path.parent.mkdir(parents=True, exist_ok=True)
    n = 0
    while True:
        candidate = path if n == 0 else path.with_name(f"{path.stem}-r{n}{path.suffix}")
        try:
            return candidate, open(candidate, "xb")
        except FileExistsError:
            n += 1


class _Syncer(threading.Thread):
    """fdatasync of one file, at most every ``interval_s``, when ``dirty`` was set since the last."""

    def __init__(self, fileno: int, interval_s: float) -> None:
        super().__init__(daemon=True, name="mcap-sync")  # a sync stuck on a dying disk never blocks exit
        self._fd, self._interval_s = os.dup(fileno), interval_s
        self.dirty, self.error = threading.Event(), None
        self._halt = threading.Event()
        self.start()

    def run(self) -> None:
        try:
            while not self._halt.wait(self._interval_s):
                if self.dirty.is_set():
                    self.dirty.clear()
                    os.fdatasync(self._fd)
        except OSError as exc:
            self.error = exc  # raised in the loop's thread at its next write
        finally:
            os.close(self._fd)

    def stop(self) -> None:
        self._halt.set()


class McapRecorder:
    def __init__(self, path: str | Path, flush_interval_s: float = 0.25, profile: str = "usv",
                 sync_interval_s: float = 0.5) -> None:
        self.path, self._file = _create_new(Path(path))
        self._sync = _Syncer(self._file.fileno(), sync_interval_s)
        self._writer = _FastWriter(self._file, chunk_size=256 * 1024, compression=CompressionType.ZSTD)
        self._writer.start(profile=profile, library="usv-formation-autopilot")
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, int] = {}
        self._seq: dict[int, int] = {}
        self._flush_interval_s = flush_interval_s
        self._last_flush = time.monotonic()
        self.messages = 0
        self.closed = False
        self.failed = ""  # why recording stopped early (an OSError), "" while it works
        self.on_fail: Callable[[str], None] | None = None

    def _channel(self, topic: str, msg) -> int:
        """Register the topic's channel (and its schema, once): ``write``, on a topic's first message."""
        name = msg.DESCRIPTOR.full_name
        sid = self._schemas.get(name)
        if sid is None:
            sid = self._writer.register_schema(name=name, encoding="protobuf", data=file_descriptor_set(type(msg)))
            self._schemas[name] = sid
        ch = self._writer.register_channel(topic=topic, message_encoding="protobuf", schema_id=sid)
        self._channels[topic] = ch
        return ch

    def _fail(self, exc: OSError) -> None:
        self.closed, self.failed = True, f"{exc.strerror or exc}"
        self._sync.stop()
        log.error("%s: recording stopped (%s); control goes on without it", self.path, self.failed)
        try:
            self._file.close()  # what was flushed stays readable, without an index
        except OSError:
            pass
        if self.on_fail is not None:
            self.on_fail(self.failed)

    def write(self, topic: str, msg, sim_time_ns: int, wall_time_ns: int | None = None,
              data: bytes | None = None) -> None:
        """``data``: msg already serialized (by a caller that sends it elsewhere too); the wall
        clock now when ``wall_time_ns`` is None. One message of ``write_many``."""
        self.write_many([(topic, msg, data)], sim_time_ns, time.time_ns() if wall_time_ns is None else wall_time_ns)

    def write_many(self, items: list[tuple[str, object, bytes | None]], sim_time_ns: int, wall_time_ns: int) -> None:
        """(topic, msg, its bytes or None to serialize it) of one instant, recorded as that many
        ``write`` calls would record them, in one call (the plant's physics tick: every vessel's
        state, command and loads; the autopilot's tick: status, command, state, target)."""
        if self.closed or not items:
            return
        try:
            channels, seqs, ids, numbers, datas = self._channels, self._seq, [], [], []
            for topic, msg, data in items:
                ch = channels.get(topic)
                if ch is None:
                    ch = self._channel(topic, msg)
                n = seqs.get(ch, 0)
                seqs[ch] = n + 1
                ids.append(ch)
                numbers.append(n)
                datas.append(msg.SerializeToString() if data is None else data)
            self._writer.add_messages(ids, wall_time_ns, datas, max(int(sim_time_ns), 0), numbers)
            self.messages += len(items)
            now = time.monotonic()
            if now - self._last_flush >= self._flush_interval_s:
                self._flush(now)
        except OSError as exc:
            self._fail(exc)

    def _flush(self, now: float) -> None:
        if self._sync.error is not None:
            raise self._sync.error
        self._writer.flush()
        self._sync.dirty.set()
        self._last_flush = now

    def add_metadata(self, name: str, data: dict[str, str]) -> None:
        if self.closed:
            return
        try:
            self._writer.add_metadata(name, {k: str(v) for k, v in data.items()})
        except OSError as exc:
            self._fail(exc)

    def close(self) -> None:
        if self.closed:
            return
        try:
            self._writer.finish()
            self._file.close()
        except OSError as exc:
            self._fail(exc)
        self._sync.stop()  # the file is closed: the kernel writes it back in its own time
        self.closed = True
