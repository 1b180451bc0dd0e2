"""The MAVLink mission protocol on the GCS link, in process over loopback sockets: upload,
download in any order, refusals that keep the old mission, a stalled upload, a restart, the
home slot of ArduPilot files, clear and set-current."""

import socket
import time

import pytest
from pymavlink.dialects.v20 import development as mav

import missions
from autopilot.link.gcs_link import GcsLink
from autopilot.link.missions import RETRIES
from autopilot.loop import Autopilot, load_values
from hauv import mission as msn
from hauv import missionfile as mf
from tests.helpers.flight import Flight
from tests.helpers.gcsclient import replies


class Client:
    def __init__(self, lk: GcsLink) -> None:
        self.lk = lk
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(0.05)
        self.g = mav.MAVLink(None, 255, 190)

    def send(self, msg) -> list:
        """Send, let the link handle it, return its replies."""
        self.sock.sendto(msg.pack(self.g), self.lk.address)
        data, addr = self.lk.sock.recvfrom(65535)
        self.lk.handle(data, addr)
        return self.replies()

    def replies(self) -> list:
        return [m for m in replies(self.sock) if m.get_type() != "HEARTBEAT"]

    def item(self, seq: int, it: msn.MissionItem, current: int = 0):
        return self.g.mission_item_int_encode(
            1, 1, seq, it.frame, it.command, current, int(it.autocontinue), it.param1,
            it.param2, it.param3, it.param4, round(it.lat_deg * 1e7), round(it.lon_deg * 1e7),
            it.alt_m, 0)

    def upload(self, items, skip_after: int | None = None, current0: int = 0) -> list:
        got = self.send(self.g.mission_count_encode(1, 1, len(items), 0))
        for _ in range(3 * len(items) + 3):
            req = [m for m in got if m.get_type() == "MISSION_REQUEST_INT"]
            ack = [m for m in got if m.get_type() == "MISSION_ACK"]
            if ack or not req:
                return got
            seq = req[-1].seq
            if skip_after is not None and seq > skip_after:
                return got
            got = self.send(self.item(seq, items[seq], current0 if seq == 0 else 0))
        return got


@pytest.fixture
def link():
    ap = Autopilot(load_values())
    lk = GcsLink(ap, [])
    cl = Client(lk)
    yield ap, lk, cl
    cl.sock.close()
    lk.close()


DEMO = mf.load(missions.path("naviator"), msn.site_from_values(load_values())).items


def same(a, b) -> bool:
    """Items equal as the wire carries them: degE7 exact, floats as float32, NaN = NaN."""
    def f(x, y):
        return (x != x and y != y) or abs(x - y) <= 1e-6 * max(1.0, abs(x))
    return (a.command, a.frame, round(a.lat_deg * 1e7), round(a.lon_deg * 1e7)) == \
        (b.command, b.frame, round(b.lat_deg * 1e7), round(b.lon_deg * 1e7)) and all(
        f(getattr(a, k), getattr(b, k)) for k in ("param1", "param2", "param3", "param4",
                                                  "alt_m"))


def all_same(xs, ys) -> bool:
    return len(xs) == len(ys) and all(same(a, b) for a, b in zip(xs, ys, strict=True))


def mf_item(m) -> msn.MissionItem:
    """A MISSION_ITEM_INT as the model's item."""
    return msn.MissionItem(m.command, m.frame, m.param1, m.param2, m.param3, m.param4,
                           m.x * 1e-7, m.y * 1e-7, m.z, bool(m.autocontinue))


def acks(got):
    return [m for m in got if m.get_type() == "MISSION_ACK"]


def test_upload_then_download_in_any_order(link):
    ap, lk, cl = link
    got = cl.upload(DEMO)
    assert acks(got)[-1].type == mav.MAV_MISSION_ACCEPTED
    assert all_same(ap.commander.mission.items, DEMO)
    count = [m for m in cl.send(cl.g.mission_request_list_encode(1, 1, 0))
             if m.get_type() == "MISSION_COUNT"][0]
    assert count.count == len(DEMO)
    back = {}
    for seq in (3, 0, 6, 1, 1, 2, 5, 4):  # out of order, one repeated (MAVProxy pipelines)
        for m in cl.send(cl.g.mission_request_int_encode(1, 1, seq, 0)):
            if m.get_type() == "MISSION_ITEM_INT":
                back[m.seq] = m
    for seq, it in enumerate(DEMO):
        m = back[seq]
        assert (m.command, m.frame, m.x, m.y) == (it.command, it.frame,
                                                  round(it.lat_deg * 1e7),
                                                  round(it.lon_deg * 1e7))
        assert m.z == pytest.approx(it.alt_m, abs=1e-6)
    bad = cl.send(cl.g.mission_request_int_encode(1, 1, 99, 0))
    assert acks(bad)[0].type == mav.MAV_MISSION_INVALID_SEQUENCE


def test_refusals_keep_the_old_mission(link):
    ap, lk, cl = link
    cl.upload(DEMO)
    unknown = list(DEMO)
    unknown[2] = msn.MissionItem(31000, msn.FRAME_MISSION)
    got = cl.upload(unknown)
    assert acks(got)[-1].type == mav.MAV_MISSION_UNSUPPORTED
    assert any("item 2" in m.text for m in got if m.get_type() == "STATUSTEXT")
    too_deep = list(DEMO)
    too_deep[2] = msn.MissionItem(msn.NAV_WAYPOINT, msn.FRAME_GLOBAL_RELATIVE_ALT_INT,
                                  lat_deg=DEMO[2].lat_deg, lon_deg=DEMO[2].lon_deg, alt_m=-9.0)
    got = cl.upload(too_deep)
    assert acks(got)[-1].type != mav.MAV_MISSION_ACCEPTED
    assert all_same(ap.commander.mission.items, DEMO)


def test_a_stalled_upload_is_dropped_and_a_repeated_count_restarts(link):
    ap, lk, cl = link
    cl.upload(DEMO)
    cl.upload(DEMO[:4], skip_after=1)  # the sender goes quiet after item 1
    now = time.monotonic()
    for k in range(RETRIES + 2):
        lk.wall(now + 0.3 * (k + 1))
    got = cl.replies()
    assert sum(m.get_type() == "MISSION_REQUEST_INT" and m.seq == 2 for m in got) == RETRIES
    assert acks(got)[-1].type == mav.MAV_MISSION_OPERATION_CANCELLED
    assert all_same(ap.commander.mission.items, DEMO)  # intact
    cl.send(cl.g.mission_count_encode(1, 1, 3, 0))  # restart mid-way with a new count
    got = cl.upload(DEMO[:3])
    assert acks(got)[-1].type == mav.MAV_MISSION_ACCEPTED and len(ap.commander.mission) == 3


def test_home_slot_clear_and_set_current(link):
    ap, lk, cl = link
    site = ap.commander.site
    home = msn.MissionItem(msn.NAV_WAYPOINT, msn.FRAME_GLOBAL, 0, 0, 0, 0, site.home_lat_deg,
                           site.home_lon_deg, site.surface_alt_amsl_m)
    # MAVProxy's `wp load` of an ArduPilot file: home in seq 0, a DO_JUMP counting it
    jump = msn.MissionItem(msn.DO_JUMP, msn.FRAME_MISSION, 2.0, 1.0)
    wire = [home, *DEMO[:3], jump, *DEMO[3:]]
    got = cl.upload(wire, current0=1)
    assert acks(got)[-1].type == mav.MAV_MISSION_ACCEPTED
    flown = ap.commander.mission.items
    assert all_same(flown[:3], DEMO[:3]) and all_same(flown[4:], DEMO[3:])
    assert flown[3].command == msn.DO_JUMP and flown[3].param1 == 1.0  # our item 1
    assert any("home slot" in m.text for m in got if m.get_type() == "STATUSTEXT")
    # downloaded in the uploader's numbering: the file comes back as it went
    count = [m for m in cl.send(cl.g.mission_request_list_encode(1, 1, 0))
             if m.get_type() == "MISSION_COUNT"][0]
    assert count.count == len(wire)
    back = [next(m for m in cl.send(cl.g.mission_request_int_encode(1, 1, seq, 0))
                 if m.get_type() == "MISSION_ITEM_INT") for seq in range(len(wire))]
    assert all_same([mf_item(m) for m in back], wire)
    cl.send(cl.g.mission_set_current_encode(1, 1, 3))
    assert ap.commander.mission_seq == 2  # wire seq 3 is our item 2
    got = cl.send(cl.g.command_long_encode(1, 1, mav.MAV_CMD_DO_SET_MISSION_CURRENT, 0,
                                           0, 0, 0, 0, 0, 0, 0))
    assert [m.result for m in got if m.get_type() == "COMMAND_ACK"] == [mav.MAV_RESULT_DENIED]
    assert ap.commander.mission_seq == 2  # home is not flown: refused, nothing changed
    # a bad item is named as the uploader numbers it
    got = cl.upload([home, *DEMO[:2], msn.MissionItem(msn.NAV_LOITER_TIME, param1=-1.0)],
                    current0=1)
    assert any("item 3:" in m.text for m in got if m.get_type() == "STATUSTEXT")
    got = cl.send(cl.g.mission_clear_all_encode(1, 1, 1))  # the fence: empty already
    assert acks(got)[-1].type == mav.MAV_MISSION_ACCEPTED and len(ap.commander.mission) > 0
    got = cl.send(cl.g.mission_clear_all_encode(1, 1, mav.MAV_MISSION_TYPE_ALL))
    assert acks(got)[-1].type == mav.MAV_MISSION_ACCEPTED and len(ap.commander.mission) == 0
    fence = [m for m in cl.send(cl.g.mission_request_list_encode(1, 1, 1))
             if m.get_type() == "MISSION_COUNT"]
    assert fence[0].count == 0 and fence[0].mission_type == 1  # no fence: an empty list


def test_ardupilot_here_items_loiter_where_the_vehicle_is(link):
    ap, lk, cl = link
    here = msn.MissionItem(msn.NAV_LOITER_TIME, msn.FRAME_GLOBAL_RELATIVE_ALT_INT, 2.0)
    items = [*DEMO[:3], here, *DEMO[4:]]  # a loiter at lat, lon, alt 0 (MAVProxy's wp load)
    assert acks(cl.upload(items))[-1].type == mav.MAV_MISSION_ACCEPTED
    assert msn.is_here(ap.commander.mission.items[3])  # here, at its depth


WP = DEMO[2]  # a waypoint beside the pad, in the air


def with_(k: int, **kw) -> list:
    """DEMO with item k replaced by WP changed by kw."""
    import dataclasses
    items = list(DEMO)
    items[k] = dataclasses.replace(WP, **kw)
    return items


@pytest.mark.parametrize("items, want", [
    (with_(2, command=31000), "UNSUPPORTED"),
    (with_(2, frame=1), "UNSUPPORTED_FRAME"),  # LOCAL_NED
    (with_(2, command=msn.NAV_LOITER_TIME, param1=-1.0), "INVALID_PARAM1"),
    (with_(2, command=msn.DO_CHANGE_SPEED, frame=msn.FRAME_MISSION, param2=99.0),
     "INVALID_PARAM2"),
    (with_(2, param3=float("inf")), "INVALID_PARAM3"),
    (with_(2, command=msn.DO_JUMP, frame=msn.FRAME_MISSION, param1=1.0, param2=float("nan")),
     "INVALID_PARAM2"),  # a param the command needs may not be NaN
    (with_(2, param4=float("inf")), "INVALID_PARAM4"),
    (with_(2, lat_deg=95.0), "INVALID_PARAM5_X"),
    (with_(2, lon_deg=200.0), "INVALID_PARAM6_Y"),
    (with_(2, alt_m=-9.0), "INVALID_PARAM7"),  # below the pool floor
])
def test_each_refusal_has_its_precise_result_and_keeps_the_old_mission(link, items, want):
    ap, lk, cl = link
    cl.upload(DEMO[:3])
    got = cl.upload(items)
    assert acks(got)[-1].type == getattr(mav, f"MAV_MISSION_{want}")
    assert any("item 2" in m.text for m in got if m.get_type() == "STATUSTEXT")
    assert all_same(ap.commander.mission.items, DEMO[:3])


def test_no_space_other_lists_and_a_flying_auto_are_refused(link):
    from hauv.modes import mode
    ap, lk, cl = link
    cl.upload(DEMO)
    got = cl.send(cl.g.mission_count_encode(1, 1, msn.MAX_ITEMS + 1, 0))
    assert acks(got)[-1].type == mav.MAV_MISSION_NO_SPACE
    got = cl.send(cl.g.mission_count_encode(1, 1, 3, mav.MAV_MISSION_TYPE_FENCE))
    assert acks(got)[-1].type == mav.MAV_MISSION_UNSUPPORTED  # no fence here
    assert acks(got)[-1].mission_type == mav.MAV_MISSION_TYPE_FENCE
    c = ap.commander
    c.mode, c.armed, c.landed = mode("AUTO"), True, False  # AUTO in flight
    got = cl.upload(DEMO[:3])
    assert acks(got)[-1].type == mav.MAV_MISSION_DENIED
    assert any("AUTO is flying" in m.text for m in got if m.get_type() == "STATUSTEXT")
    got = cl.send(cl.g.mission_clear_all_encode(1, 1, 0))
    assert acks(got)[-1].type == mav.MAV_MISSION_DENIED
    assert all_same(c.mission.items, DEMO)


def test_the_last_item_again_gets_the_same_ack(link):
    """A lost final MISSION_ACK: the sender repeats its last item, and is answered again."""
    ap, lk, cl = link
    got = cl.upload(DEMO[:3])
    assert acks(got)[-1].type == mav.MAV_MISSION_ACCEPTED
    again = cl.send(cl.item(2, DEMO[2]))
    assert [a.type for a in acks(again)] == [mav.MAV_MISSION_ACCEPTED]
    assert not any(m.get_type() == "MISSION_REQUEST_INT" for m in again)
    assert not acks(cl.send(cl.item(1, DEMO[1])))  # any other item: not part of an upload
    assert len(ap.commander.mission) == 3


def test_a_mission_that_ends_in_a_landing_says_so_before_the_disarm():
    """The landing that ends a mission: its last item reached and the mission complete go out
    before the HEARTBEAT that says disarmed (a ground station that stops listening at the
    disarm, as a test waiting for the landing does, has heard them)."""
    f = Flight()
    f.boot()
    mission = msn.validate([msn.MissionItem(msn.NAV_TAKEOFF, alt_m=1.0),
                            msn.MissionItem(msn.NAV_LAND)], f.c.site)
    assert f.c.set_mission(mission).ok and f.c.start_mission(f.ap.state).ok
    assert f.run(10.0, lambda: f.c.armed)
    assert f.run(30.0, lambda: not f.c.armed)
    f.run(0.1)
    armed = mav.MAV_MODE_FLAG_SAFETY_ARMED
    kinds = [(m.get_type(), m) for m in f.sent]
    last_armed = max(i for i, (k, m) in enumerate(kinds)
                     if k == "HEARTBEAT" and m.base_mode & armed)
    disarm = next(i for i, (k, m) in enumerate(kinds) if i > last_armed and k == "HEARTBEAT")
    reached = [i for i, (k, m) in enumerate(kinds) if k == "MISSION_ITEM_REACHED" and m.seq == 1]
    complete = [i for i, (k, m) in enumerate(kinds) if k == "MISSION_CURRENT"
                and m.mission_state == mav.MISSION_STATE_COMPLETE]
    assert reached and complete, (reached, complete)
    assert reached[0] < disarm and complete[0] < disarm, (reached, complete, disarm)
