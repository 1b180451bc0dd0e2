"""A datagram of several MAVLink messages is cut by each message's own length and each piece
decoded by pymavlink's `decode`; whatever the pieces, the messages are the stream parser's
(hypothesis, derandomized): valid MAVLink 1 and 2 messages, signed ones, garbage, cut-short
ones and unknown incompatibility flags, in any order."""

from hypothesis import given, settings
from hypothesis import strategies as hs
from pymavlink.dialects.v20 import common as mavlink

from hauv.datagram import DatagramParser
from sim.hil import HilCodec
from sim.model import load_config
from sim.simulator import Simulator

SETTINGS = settings(max_examples=400, derandomize=True, deadline=None)


def _packed(kind: int, k: int, v1: bool = False, signed: bool = False) -> bytes:
    mav = mavlink.MAVLink(None, srcSystem=1 + k % 7, srcComponent=1)
    mav.seq = k % 256
    if v1 and kind == 2:  # MAVLink 1 has no message ids past 255
        kind = 0
    msg = (mavlink.MAVLink_heartbeat_message(2, 3, 4, k, 5, 3) if kind == 0
           else mavlink.MAVLink_hil_sensor_message(k, 0.1, 0.2, -9.8, 0, 0, 0, 0.2, 0, 0.4,
                                                   1013.25, 0, 0, 20, 0x1FFF)
           if kind == 1 else mavlink.MAVLink_debug_float_array_message(
               k, b"esc", 7, [0.5 * i for i in range(58)])
           if kind == 2 else mavlink.MAVLink_statustext_message(6, b"x" * (k % 50)))
    data = bytearray(msg.pack(mav, force_mavlink1=v1))
    if signed and not v1:  # the flag and 13 bytes of signature (no key here: not checked)
        data[2] |= 0x01
        data += bytes(range(13))
        # the CRC covers the flags byte: repack its CRC as pymavlink would
        crc = mavlink.x25crc(data[1:-15])
        crc.accumulate(bytes([msg.crc_extra]))
        data[-15:-13] = crc.crc.to_bytes(2, "little")
    return bytes(data)


PIECE = hs.one_of(
    hs.builds(_packed, hs.integers(0, 3), hs.integers(0, 10 ** 6), hs.booleans(),
              hs.booleans()),
    hs.binary(min_size=1, max_size=40),  # garbage
    hs.builds(lambda d, cut: d[:max(1, len(d) - cut)],  # cut short
              hs.builds(_packed, hs.integers(0, 3), hs.integers(0, 1000)),
              hs.integers(1, 30)),
    hs.builds(lambda d, flag: d[:2] + bytes([flag]) + d[3:],  # another incompat flag
              hs.builds(_packed, hs.integers(0, 3), hs.integers(0, 1000)),
              hs.integers(2, 255)),
    hs.builds(lambda d, at, b: d[:at % len(d)] + bytes([b]) + d[at % len(d) + 1:],  # a flip
              hs.builds(_packed, hs.integers(0, 3), hs.integers(0, 1000)),
              hs.integers(0, 400), hs.integers(0, 255)),
)


def _fresh() -> mavlink.MAVLink:
    mav = mavlink.MAVLink(None)
    mav.robust_parsing = True
    return mav


def _key(m) -> tuple:
    if m.get_type() == "BAD_DATA":
        return ("BAD_DATA", bytes(m.data))
    return (m.get_type(), bytes(m.get_msgbuf()), m.get_seq(), m.get_srcSystem())


def _stream(data: bytes) -> tuple[list | None, bool]:
    mav = _fresh()
    try:
        msgs = mav.parse_buffer(data) or []
    except Exception:  # noqa: BLE001 - as DatagramParser reports it: None
        return None, False
    return [_key(m) for m in msgs], len(mav.buf) > mav.buf_index


@SETTINGS
@given(hs.lists(PIECE, max_size=6))
def test_any_datagram_gives_the_stream_parsers_messages(pieces):
    data = b"".join(pieces)
    want, leftover = _stream(data)
    parser = DatagramParser(_fresh())
    got = parser.messages(data)
    assert (None if got is None else [_key(m) for m in got]) == want
    if got is not None:
        assert parser.leftover == leftover
    # and the parser is fresh for the next datagram: one whole message is just itself
    one = _packed(0, 42)
    assert [_key(m) for m in parser.messages(one)] == _stream(one)[0]
    assert not parser.leftover


def test_the_sims_datagrams_are_cut_not_streamed(monkeypatch):
    """The sim's datagrams with HIL_SENSOR and the ESC array, GPS or battery are decoded piece
    by piece: the stream parser is never called on them."""
    sim, codec = Simulator(load_config(), seed=1), HilCodec()
    sim.step([0.0] * 8, False)
    datagrams = []
    for _ in range(400):
        datagrams.append(codec.frame(sim.output))
        sim.step([0.0] * 8, False)
    several = [d for d in datagrams if len(_stream(d)[0]) > 1]
    assert len(several) >= 100  # ESC at 100 Hz, GPS at 10 Hz
    want = [_stream(d)[0] for d in several]
    mav = _fresh()
    parser = DatagramParser(mav)

    def refused(_data):
        raise AssertionError("the stream parser was called on whole messages")

    monkeypatch.setattr(mav, "parse_buffer", refused)
    assert [[_key(m) for m in parser.messages(d)] for d in several] == want
