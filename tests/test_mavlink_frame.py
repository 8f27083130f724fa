"""mavlink_frame.pack gives the bytes pymavlink's own pack gives, for every kind of message the
vehicle sends (scalars, char fields, arrays, extensions, all-zero payloads)."""

from collections import Counter

from pymavlink.dialects.v20 import common as mav

from autopilot.mavlink_frame import pack
from autopilot.mavlink_streams import DEFAULT_INTERVALS_S, Streams, Telemetry
from autopilot.param_store import ParamEncoding
from autopilot.telemetry_encode import ENCODERS, autopilot_version


def _link(seq: int) -> mav.MAVLink:
    link = mav.MAVLink(None, srcSystem=7, srcComponent=1)
    link.seq = seq
    return link


def _messages(e):
    streams = Streams(7, e, lambda m: None, Counter(rejected_input=3), ParamEncoding.C_CAST)
    streams.home = (59.43, 10.48)
    t = Telemetry(123456, 59.4371, 10.4792, 1.0, 2.0, 0.3, 2.1, -0.1, 0.02, 0.4, -0.01, fix_type=6, commands=True,
                  armed=True, throttle_pct=37.0, prearm_ok=True)
    out = [m for mid in DEFAULT_INTERVALS_S if mid in ENCODERS for m in ENCODERS[mid](e, t, streams)]
    out += [autopilot_version(e, 7, ParamEncoding.C_CAST), e.system_time_encode(1_700_000_000_000_000, 4321),
            e.system_time_encode(0, 0), e.heartbeat_encode(11, 3, 129, 6, 4), e.statustext_encode(4, b"leader lost"),
            e.param_value_encode(b"FORM_DIST_M", 5.0, 9, 120, 17), e.command_ack_encode(400, 0),
            e.named_value_float_encode(0, b"FORM_DERR", 0.0),
            e.battery_status_encode(0, 1, 2, 2500, [4100, 4100, 4100] + [65535] * 7, 120, 1500, 800, 87, 0, 1,
                                    [0, 0, 0, 0], 0, 0),
            e.file_transfer_protocol_encode(0, 7, 1, bytes(range(251)))]
    return out


def test_frames_equal_pymavlink_for_every_message_the_vehicle_sends():
    kinds = set()
    for seq in (0, 1, 200, 255):
        fast, slow = _messages(_link(seq)), _messages(_link(seq))
        assert len(fast) == len(slow) >= 15
        for a, b in zip(fast, slow):
            frame = pack(a, _link(seq))
            assert frame == b.pack(_link(seq)), a.get_type()
            assert bytes(a.get_msgbuf()) == frame and a.get_seq() == seq
            kinds.add(a.get_type())
    parsed = _link(0).parse_char(pack(_link(0).system_time_encode(5, 6), _link(9)))
    assert parsed.get_type() == "SYSTEM_TIME" and (parsed.time_unix_usec, parsed.time_boot_ms) == (5, 6)
    assert parsed.get_seq() == 9 and parsed.get_srcSystem() == 7
    assert {"GLOBAL_POSITION_INT", "ATTITUDE", "SYS_STATUS", "NAMED_VALUE_FLOAT", "BATTERY_STATUS"} <= kinds


def test_signed_links_are_left_to_pymavlink():
    a, b = _link(3), _link(3)
    for link in (a, b):
        link.signing.secret_key, link.signing.sign_outgoing, link.signing.timestamp = bytes(32), True, 1000
    assert pack(a.system_time_encode(1, 2), a) == b.system_time_encode(1, 2).pack(b)


def test_frame_crcs_come_from_fastcrc_and_equal_pymavlinks_python_crc():
    """pyproject.toml depends on fastcrc so that pymavlink's dialect (every frame sent and parsed)
    and its generator's x25crc (frame_screen.py's check) compute the X.25 CRC in compiled code;
    the CRCs must be those of pymavlink's pure-Python reference, whatever the bytes and the seed."""
    import random

    from pymavlink.generator import mavcrc

    assert mav.x25crc is mav._x25crc_fast and mavcrc.x25crc is mavcrc.x25crc_fast, "fastcrc not installed"
    rng = random.Random(3)
    for n in list(range(0, 40)) + [255, 280, 4096]:
        data = rng.randbytes(n)
        want = mavcrc.x25crc_slow(data)
        assert mav.x25crc(data).crc == mavcrc.x25crc(data).crc == want.crc, n
        split = rng.randint(0, n)  # accumulated in two parts, as the parser adds CRC_EXTRA
        fast = mav.x25crc(data[:split])
        fast.accumulate(data[split:])
        assert fast.crc == want.crc
