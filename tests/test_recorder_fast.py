"""The recorder's fast Message path writes exactly the bytes mcap's own Writer writes."""

import io
import random

from mcap.writer import CompressionType, Writer

from autopilot.recorder import _FastWriter


def _file(writer_cls, chunk_size: int) -> bytes:
    out = io.BytesIO()
    w = writer_cls(out, chunk_size=chunk_size, compression=CompressionType.ZSTD)
    w.start(profile="usv", library="test")
    sid = w.register_schema(name="s", encoding="protobuf", data=b"schema")
    channels = [w.register_channel(topic=f"t{i}", message_encoding="protobuf", schema_id=sid) for i in range(3)]
    rng = random.Random(7)
    for k in range(2000):
        ch = channels[rng.randrange(3)]
        log_time = 10_000 + k * 1000 + rng.randrange(-5000, 5000)  # not monotonic, as wall clocks are not
        w.add_message(channel_id=ch, log_time=log_time, data=bytes(rng.randrange(256) for _ in range(rng.randrange(60))),
                      publish_time=k * 10, sequence=k)
        if k % 500 == 499:
            w.flush()
    w.finish()
    return out.getvalue()


def test_fast_writer_bytes_equal_mcap_writer():
    for chunk_size in (1024, 256 * 1024):
        assert _file(_FastWriter, chunk_size) == _file(Writer, chunk_size)


def test_fast_writer_takes_its_fast_path():
    w = _FastWriter(io.BytesIO(), chunk_size=1024)
    assert w._fast is not None, "mcap's Writer internals moved: the recorder fell back to the slow path"


def _write_until(rec, cond, timeout_s: float = 5.0) -> None:
    import time

    from autopilot.msgs import ControllerStatus

    end = time.monotonic() + timeout_s
    while time.monotonic() < end and not cond():
        rec.write("usv/2/status", ControllerStatus(seq=1), 1)
        time.sleep(0.002)


def test_the_recorder_syncs_flushed_data_to_the_disk_and_a_failed_sync_stops_recording(tmp_path, monkeypatch):
    """fdatasync runs on the recorder's own thread after flushes (a killed process keeps the page
    cache, a failing disk does not); when it fails, recording stops as on a failed write: once,
    told through on_fail, the loop's write never raising."""
    import errno
    import os

    import autopilot.recorder as recorder

    synced, real = [], os.fdatasync
    monkeypatch.setattr(recorder.os, "fdatasync", lambda fd: (synced.append(fd), real(fd)))
    rec = recorder.McapRecorder(tmp_path / "a.mcap", flush_interval_s=0.01, sync_interval_s=0.02)
    _write_until(rec, lambda: len(synced) >= 3)
    assert len(synced) >= 3 and not rec.closed
    rec.close()

    def fail(fd):
        raise OSError(errno.EIO, "Input/output error")

    monkeypatch.setattr(recorder.os, "fdatasync", fail)
    told = []
    rec = recorder.McapRecorder(tmp_path / "b.mcap", flush_interval_s=0.01, sync_interval_s=0.02)
    rec.on_fail = told.append
    _write_until(rec, lambda: rec.closed)
    assert rec.closed and rec.failed == "Input/output error" and told == ["Input/output error"]
    rec.close()  # nothing left to do: no raise


def test_write_many_records_what_as_many_writes_record(tmp_path):
    """The plant's batched records: the same messages (topic, sequence, times, bytes) in the same
    order, the same statistics and the same per-channel index, read back as Foxglove reads a
    file (make_reader, through the index); only where a chunk ends may differ. ~1.7 MB: chunks of
    256 kB end inside and between the batches."""
    from mcap.reader import make_reader

    from autopilot.msgs import EnvironmentLoads, VesselState
    from autopilot.recorder import McapRecorder

    rng = random.Random(11)
    ticks = []
    for k in range(1200):
        batch = [(f"usv/{v}/state", VesselState(vessel_id=v, x_n_m=rng.uniform(-1e3, 1e3), stamp_ns=k), None)
                 for v in range(2, 12)]
        loads = [EnvironmentLoads(vessel_id=v, d_u_n=rng.uniform(-1e4, 1e4)) for v in range(2, 12)]
        batch += [(f"usv/{m.vessel_id}/loads", m, m.SerializeToString()) for m in loads]  # bytes given, as sent
        ticks.append((k * 10_000_000, 1_700_000_000_000_000_000 + k * 9_000_000 + rng.randrange(-10**6, 10**6), batch))
    one, many = McapRecorder(tmp_path / "one.mcap"), McapRecorder(tmp_path / "many.mcap")
    for sim, wall, batch in ticks:
        for topic, msg, data in batch:
            one.write(topic, msg, sim, wall, data)
        many.write_many(batch, sim, wall)
    assert one.messages == many.messages == 1200 * 20
    one.close()
    many.close()

    def read(path):
        with open(path, "rb") as f:
            r = make_reader(f)
            s = r.get_summary()
            msgs = [(c.topic, m.sequence, m.log_time, m.publish_time, m.data) for _, c, m in r.iter_messages(log_time_order=False)]
            per_topic = {c.topic: [m.sequence for _, _, m in r.iter_messages(topics=[c.topic])] for c in s.channels.values()}
        counts = {s.channels[k].topic: v for k, v in s.statistics.channel_message_counts.items()}
        return msgs, per_topic, counts, (s.statistics.message_start_time, s.statistics.message_end_time), len(s.chunk_indexes)

    a, b = read(tmp_path / "one.mcap"), read(tmp_path / "many.mcap")
    assert a[:4] == b[:4]
    assert a[4] > 4 and b[4] > 4  # several chunks, the index used to read every channel back
