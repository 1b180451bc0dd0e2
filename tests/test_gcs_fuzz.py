"""A seeded fuzz of the GCS link in process: random bytes, and every message type the link
handles with random, NaN, infinite and out-of-range fields. Nothing may raise, the process
state stays consistent, and a valid request is still answered afterwards."""

import math
import random
import socket

from pymavlink.dialects.v20 import development as mav

from autopilot.link.gcs_link import GcsLink
from autopilot.loop import Autopilot, load_values
from sim.model import load_config
from sim.simulator import Simulator
from tests.helpers.flight import run
from tests.helpers.garbage import GCS_TYPES as TYPES

COMMANDS = [400, 176, 22, 21, 20, 300, 512, 511, 262, 224, 520, 31999]


def field_value(rng: random.Random, kind: str, length: int):
    if kind == "char":
        return bytes(rng.getrandbits(7) for _ in range(length))
    if length > 1:
        return [field_value(rng, kind, 1) for _ in range(length)]
    if kind in ("float", "double"):
        return rng.choice([math.nan, math.inf, -math.inf, 0.0, 1.0, -1.0, 1e30, -1e30,
                           rng.uniform(-1e4, 1e4), 21196.0, 4.0, 1.0])
    bits = {"uint8_t": 8, "int8_t": 8, "uint16_t": 16, "int16_t": 16, "uint32_t": 32,
            "int32_t": 32, "uint64_t": 64, "int64_t": 64}[kind]
    if kind.startswith("u"):
        return rng.choice([0, 1, 2**bits - 1, rng.getrandbits(bits)])
    return rng.choice([0, 1, -1, -(2 ** (bits - 1)), 2 ** (bits - 1) - 1,
                       rng.getrandbits(bits - 1)])


def random_message(rng: random.Random, name: str):
    cls = mav.mavlink_map[getattr(mav, f"MAVLINK_MSG_ID_{name}")]
    args = []
    lengths = dict(zip(cls.ordered_fieldnames, cls.array_lengths, strict=True))
    for name_, ftype in zip(cls.fieldnames, cls.fieldtypes, strict=True):
        args.append(field_value(rng, ftype, lengths[name_] or 1))
    msg = cls(*args)
    if hasattr(msg, "target_system") and rng.random() < 0.8:
        msg.target_system, msg.target_component = 1, rng.choice([0, 1])
    if hasattr(msg, "command") and name.startswith("COMMAND"):
        msg.command = rng.choice(COMMANDS)
    return msg


def test_the_gcs_link_survives_a_seeded_fuzz_and_still_answers():
    rng = random.Random(7)
    ap = Autopilot(load_values())
    sim = Simulator(load_config(), seed=1)
    run(sim, ap, 1.2)
    gcs = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    gcs.bind(("127.0.0.1", 0))
    lk = GcsLink(ap, [])
    g = mav.MAVLink(None, 255, 190)
    sent = 0
    for k in range(3000):
        if k % 5 == 0:
            data = bytes(rng.getrandbits(8) for _ in range(rng.randint(0, 300)))
        else:
            msg = random_message(rng, rng.choice(TYPES))
            try:
                data = msg.pack(g)
            except Exception:  # noqa: BLE001 - pymavlink refuses some values: not sent
                continue
            if rng.random() < 0.1:
                data = data[: rng.randint(0, len(data))]
        lk.handle(data, ("127.0.0.1", 40000 + k % 7))
        lk.wall(1e9 + k)  # mission timeouts run too
        sent += 1
        if k % 50 == 0:
            run(sim, ap, 0.05)  # the autopilot keeps ticking meanwhile
            lk.after_tick(ap.last_output)
    assert sent > 2900  # nearly every random message could be packed and was sent
    # still answers, and still in a state a pilot can use
    ping = g.command_long_encode(1, 1, mav.MAV_CMD_REQUEST_MESSAGE, 0,
                                 mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION, 0, 0, 0, 0, 0, 0)
    gcs.settimeout(0.2)
    lk.handle(ping.pack(g), gcs.getsockname())
    parser = mav.MAVLink(None, 255, 190)
    got = []
    try:
        while True:
            got += parser.parse_buffer(gcs.recv(65535)) or []
    except TimeoutError:
        pass
    assert any(m.get_type() == "AUTOPILOT_VERSION" for m in got)
    assert all(math.isfinite(x) for x in ap.commander.v.values() if isinstance(x, float))
    for d in lk.table.decls.values():  # whatever was accepted is inside its bounds
        assert d.min <= d.value <= d.max and ap.v[d.name] == d.value
    assert all(math.isfinite(x) for it in ap.commander.mission.items
               for x in (it.param1, it.param2, it.param3, it.lat_deg, it.lon_deg, it.alt_m))
    lk.close()
    gcs.close()
