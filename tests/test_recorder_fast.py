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
