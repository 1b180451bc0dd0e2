"""A refused request changes nothing, and one sender cannot crowd out the others (found by an
independent red-team run through the public GCS port): in-process lockstep flights
(tests/flight.py) with the ground station's requests as MAVLink bytes through the link."""

from __future__ import annotations

import math
import socket
import threading
import time

from pymavlink.dialects.v20 import development as mav

from autopilot.link import gcs_link
from autopilot.link.gcs_link import MAX_DATAGRAM_B
from autopilot.link.sim_link import BATCH, serve
from tests.helpers.flight import GCS_ADDR, Flight

OTHER = ("127.0.0.1", 10)
HOME = (40.5215, -74.4613)  # world.yaml's home


def flying(height_m: float = 1.5) -> Flight:
    f = Flight()
    f.takeoff(height_m)
    return f


def ack(f: Flight, cmd: int) -> int:
    acks = [m for m in f.of("COMMAND_ACK") if m.command == cmd]
    assert acks, f"no COMMAND_ACK for {cmd}"
    return acks[-1].result


def reposition(f: Flight, speed: float, lat: float, lon: float, alt_amsl: float) -> int:
    f.send(f.g.command_int_encode(1, 1, mav.MAV_FRAME_GLOBAL, mav.MAV_CMD_DO_REPOSITION, 0, 0,
                                  speed, mav.MAV_DO_REPOSITION_FLAGS_CHANGE_MODE, 0, math.nan,
                                  round(lat * 1e7), round(lon * 1e7), alt_amsl))
    return ack(f, mav.MAV_CMD_DO_REPOSITION)


def test_a_refused_reposition_leaves_rtl_land_and_the_target_as_they_were():
    f = flying()
    surface_amsl = f.ap.v["surface_alt_amsl_m"]
    assert f.c.set_mode("RTL", f.ap.state).ok
    rtl = f.c.behaviour
    assert reposition(f, -1, *HOME, surface_amsl + 1000.0) == mav.MAV_RESULT_DENIED  # fence
    assert f.c.mode.name == "RTL" and f.c.behaviour is rtl
    assert f.c.set_mode("LAND", f.ap.state).ok
    assert reposition(f, -1, *HOME, math.inf) == mav.MAV_RESULT_DENIED
    assert f.c.mode.name == "LAND"
    assert f.c.set_mode("GUIDED", f.ap.state).ok
    target, speed = f.c.guided_target, f.c.speed_max_m_s
    north_3m = HOME[0] + math.degrees(3.0 / 6378137.0)
    assert reposition(f, 1000.0, north_3m, HOME[1], surface_amsl + 1.5) == \
        mav.MAV_RESULT_DENIED  # the speed: refused before the target is taken
    assert (f.c.guided_target, f.c.speed_max_m_s) == (target, speed)
    assert reposition(f, 2.0, north_3m, HOME[1], surface_amsl + 1.5) == mav.MAV_RESULT_ACCEPTED
    assert f.c.speed_max_m_s == 2.0 and abs(f.c.guided_target[0] - 3.0) < 0.05


def test_a_refused_mission_start_keeps_the_mode_it_was_flying():
    f = flying()

    def upload(top_m: float) -> int:
        items = [(mav.MAV_CMD_NAV_WAYPOINT, 2.0, 0.0, 1.5),
                 (mav.MAV_CMD_NAV_WAYPOINT, 0, 0, top_m)]
        f.send(f.g.mission_count_encode(1, 1, len(items), 0))
        for seq, (cmd, n, _e, h) in enumerate(items):
            f.send(f.g.mission_item_int_encode(
                1, 1, seq, mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, cmd, 0, 1, 0, 0, 0, 0,
                round((HOME[0] + math.degrees(n / 6378137.0)) * 1e7), round(HOME[1] * 1e7), h,
                0))
        return f.of("MISSION_ACK")[-1].type

    assert upload(20.0) == mav.MAV_MISSION_DENIED  # over the fence: refused as it arrives
    assert upload(5.0) == mav.MAV_MISSION_ACCEPTED
    assert f.ap.params.set("FENCE_ALT_M", 4.0)[0]  # and now the fence is below an item
    assert f.c.set_mode("RTL", f.ap.state).ok  # AUTO would refuse it, as MISSION_START must
    rtl = f.c.behaviour
    f.send(f.g.command_long_encode(1, 1, mav.MAV_CMD_MISSION_START, 0, 0, 0, 0, 0, 0, 0, 0))
    assert ack(f, mav.MAV_CMD_MISSION_START) == mav.MAV_RESULT_DENIED
    assert f.c.mode.name == "RTL" and f.c.behaviour is rtl
    f.step()
    assert f.of("HEARTBEAT")[-1].custom_mode == f.c.mode.number


def test_items_without_a_position_download_whatever_their_x_and_y():
    f = Flight()
    f.boot()
    odd = [(mav.MAV_CMD_NAV_TAKEOFF, 0.0, 0.0, 1.5),
           (mav.MAV_CMD_DO_CHANGE_SPEED, math.nan, math.nan, math.nan),
           (mav.MAV_CMD_NAV_RETURN_TO_LAUNCH, 1e30, -1e30, 0.0)]
    f.send(f.g.mission_count_encode(1, 1, len(odd), 0))
    for seq, (cmd, x, y, z) in enumerate(odd):  # MISSION_ITEM: float x and y
        p1 = 1.0 if cmd == mav.MAV_CMD_DO_CHANGE_SPEED else 0.0
        f.send(f.g.mission_item_encode(1, 1, seq, mav.MAV_FRAME_GLOBAL_RELATIVE_ALT, cmd, 0, 1,
                                       p1, 1.0 if p1 else 0.0, 0, 0, x, y, z, 0))
    assert f.of("MISSION_ACK")[-1].type == mav.MAV_MISSION_ACCEPTED
    for seq, (cmd, _x, _y, _z) in enumerate(odd):
        f.send(f.g.mission_request_int_encode(1, 1, seq, 0))
        item = f.of("MISSION_ITEM_INT")[-1]
        assert (item.seq, item.command) == (seq, cmd)
        if seq:
            assert (item.x, item.y) == (0, 0)  # unused, as the protocol sends them
    assert f.link.unsendable == 0 and f.link.bad_datagrams == 0


def test_a_second_ground_station_cannot_take_over_an_upload():
    f = Flight()
    f.boot()
    f.send(f.g.mission_count_encode(1, 1, 2, 0))
    f.link.handle(f.g.mission_count_encode(1, 1, 5, 0).pack(f.g), OTHER)
    assert f.of("MISSION_ACK")[-1].type == mav.MAV_MISSION_DENIED
    for seq in range(2):
        f.send(f.g.mission_item_int_encode(1, 1, seq, mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                                           mav.MAV_CMD_NAV_WAYPOINT, 0, 1, 0, 0, 0, 0,
                                           round(HOME[0] * 1e7), round(HOME[1] * 1e7), 1.0, 0))
    assert f.of("MISSION_ACK")[-1].type == mav.MAV_MISSION_ACCEPTED
    assert len(f.c.mission.items) == 2


def test_a_crowd_of_senders_is_capped_and_the_configured_station_kept():
    f = Flight()
    f.boot()
    f.link.outs = [GCS_ADDR]
    for port in range(1000, 1400):
        f.link.handle(f.g.heartbeat_encode(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0,
                                           0).pack(f.g), ("127.0.0.1", port))
    assert len(f.link.peers) == gcs_link.MAX_PEERS
    assert ("127.0.0.1", 1399) in f.link.peers  # the newest are answered, the stalest dropped


def frame_turn(n: int, each_s: float = 0.0) -> int:
    """serve() on two sockets: n datagrams queued on one (each taking each_s to handle), then
    one on the other; how many of the flood were handled before that one."""
    flood, quiet = (socket.socket(socket.AF_INET, socket.SOCK_DGRAM) for _ in range(2))
    sender = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        for s in (flood, quiet):
            s.bind(("127.0.0.1", 0))
        for k in range(n):
            sender.sendto(b"%d" % k, flood.getsockname())
        sender.sendto(b"frame", quiet.getsockname())
        order: list[bytes] = []
        done = threading.Event()

        def take(data: bytes, _addr) -> None:
            if each_s and data != b"frame":
                time.sleep(each_s)
            order.append(data)
            if len(order) == n + 1:
                done.set()
        th = threading.Thread(target=serve, args=([(flood, take), (quiet, take)],
                                                  done.is_set))
        th.start()
        th.join(timeout=20.0)
        assert not th.is_alive()
        return order.index(b"frame")
    finally:
        for s in (flood, quiet, sender):
            s.close()


def test_a_flood_on_one_socket_does_not_starve_another():
    assert frame_turn(4 * BATCH) <= BATCH  # its turn came after one batch of the flood


def test_slow_handlers_on_one_socket_give_the_other_its_turn_within_a_round():
    """Datagrams that each take 2 ms (a big one to parse): the other socket's waits a round's
    time of them (ROUND_S), not a batch."""
    turn = frame_turn(2 * BATCH, 0.002)
    assert turn < BATCH // 4, turn


def test_unsigned_writes_from_a_crowd_are_refused_without_an_unbounded_record():
    import hashlib

    from autopilot.link import signing
    f = Flight()
    f.boot()
    f.link.signing = signing.Guard(f.link.mav, hashlib.sha256(b"secret").digest())
    value = f.ap.v["HGT_KP"]
    for port in range(2000, 3000):
        f.link.handle(f.g.param_set_encode(1, 1, b"HGT_KP", 2.0, 9).pack(f.g),
                      ("127.0.0.1", port))
    assert f.link.signing.refused == 1000 and f.ap.v["HGT_KP"] == value
    assert f.link.signing.warned <= signing.WARNED_MAX
    texts = [t for _, t in f.texts() if "Signing: unsigned PARAM_SET refused" in t]
    assert signing.WARNED_MAX // 2 <= len(texts) <= signing.WARNED_MAX  # then they wait


def test_a_datagram_is_read_up_to_its_cap_and_the_rest_dropped():
    f = Flight()
    f.boot()
    beat = f.g.heartbeat_encode(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, 0).pack(f.g)
    pad = beat * (MAX_DATAGRAM_B // len(beat) + 1)  # whole frames, just past the cap
    bad = f.link.bad_datagrams
    f.link.handle(f.g.param_set_encode(1, 1, b"HGT_KP", 1.5, 9).pack(f.g) + pad
                  + f.g.param_set_encode(1, 1, b"HGT_KP", 2.0, 9).pack(f.g), ("127.0.0.1", 2000))
    assert f.link.bad_datagrams == bad + 1 and f.ap.v["HGT_KP"] == 1.5  # the first set only
    f.link.handle(f.g.param_set_encode(1, 1, b"HGT_KP", 2.0, 9).pack(f.g), ("127.0.0.1", 2000))
    assert f.ap.v["HGT_KP"] == 2.0  # the second, in a datagram of its own
