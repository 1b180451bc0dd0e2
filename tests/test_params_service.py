"""Parameters over MAVLink: the list, a read, a set that takes effect at once and persists in
--state-dir, refusals that keep the value and say why, and a restart that finds them."""

import math
import socket
import time

import pytest
from pymavlink.dialects.v20 import development as mav

from autopilot.link.gcs_link import GcsLink
from autopilot.loop import Autopilot, load_values
from autopilot.statedir import StateDir
from tests.helpers.gcsclient import exchange
from tests.helpers.sitlproc import Sitl
from tests.helpers.udpgcs import Gcs


def make(tmp_path):
    ap = Autopilot(load_values())
    gcs = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    gcs.bind(("127.0.0.1", 0))
    lk = GcsLink(ap, [], state=StateDir(tmp_path / "state"))
    return ap, lk, gcs


def talk(lk, gcs, msg, g) -> list:
    return exchange(lk, gcs, msg.pack(g))


def test_list_read_set_refuse_and_persist(tmp_path):
    ap, lk, gcs = make(tmp_path)
    g = mav.MAVLink(None, 255, 190)
    got = [m for m in talk(lk, gcs, g.param_request_list_encode(1, 1), g)
           if m.get_type() == "PARAM_VALUE"]
    names = {m.param_id for m in got}
    assert len(got) == len(lk.table) == got[0].param_count and "CUT_BAND_M" in names
    assert all(m.param_type == mav.MAV_PARAM_TYPE_REAL32 for m in got)
    read = talk(lk, gcs, g.param_request_read_encode(1, 1, b"CUT_BAND_M", -1), g)
    assert read[0].param_value == 0.08 or abs(read[0].param_value - 0.08) < 1e-7
    # a set takes effect at once: the cut's band, and is written to the state dir
    got = talk(lk, gcs, g.param_set_encode(1, 1, b"CUT_BAND_M", 0.12,
                                           mav.MAV_PARAM_TYPE_REAL32), g)
    echo = [m for m in got if m.get_type() == "PARAM_VALUE"]
    assert abs(echo[0].param_value - 0.12) < 1e-7 and ap.cut.p.band_m == 0.12
    assert "CUT_BAND_M: 0.12" in (tmp_path / "state" / "params.yaml").read_text()
    # refusals: out of range, not whole, unknown, NaN; the value stays and the reason is said
    for name, value, why in ((b"CUT_BAND_M", 7.0, "CUT_BAND_M"), (b"ALLOC_ITER", 2.5, "whole"),
                             (b"NO_SUCH", 1.0, "no such"), (b"RATE_KP", math.nan, "finite")):
        got = talk(lk, gcs, g.param_set_encode(1, 1, name, value, 9), g)
        texts = [m.text for m in got if m.get_type() == "STATUSTEXT"]
        assert any(why in t for t in texts), (name, texts)
    assert ap.cut.p.band_m == 0.12 and ap.att_ctl.g.rate_kp == 12.0
    # gains take effect at once too (blended again on the next tick)
    talk(lk, gcs, g.param_set_encode(1, 1, b"RATE_KP", 9.0, 9), g)
    assert ap.gains.sets[0][0].rate_kp == 9.0
    lk.close()
    gcs.close()


def param(gcs: Gcs, name: str) -> float:
    """PARAM_REQUEST_READ by name, sent again every 0.5 s until answered."""
    gcs.last.pop("PARAM_VALUE", None)
    due = [0.0]

    def ask() -> None:
        if time.monotonic() >= due[0]:
            due[0] = time.monotonic() + 0.5
            gcs.conn.mav.param_request_read_send(1, 1, name.encode(), -1)
    gcs.wait(lambda: gcs.last["PARAM_VALUE"].param_id == name, 5, f"the value of {name}",
             each=ask)
    return gcs.last["PARAM_VALUE"].param_value


@pytest.mark.sitl
def test_a_restart_finds_the_set_values(tmp_path):
    """Set a parameter and upload a mission over MAVLink on the running SITL, stop both
    processes, start again on the same --state-dir: the accepted set and mission are there,
    the refused ones never were."""
    from hauv import mission as msn
    from tests.helpers.udpgcs import upload
    state = tmp_path / "state"
    site = msn.site_from_values(load_values())
    lat, lon = msn.from_local(4.0, 0.0, site)
    items = [msn.MissionItem(msn.NAV_TAKEOFF, alt_m=1.2),
             msn.MissionItem(msn.NAV_WAYPOINT, lat_deg=lat, lon_deg=lon, alt_m=-1.0),
             msn.MissionItem(msn.NAV_RETURN_TO_LAUNCH)]
    sitl = Sitl(tmp_path / "run1", "--state-dir", str(state))
    try:
        gcs = Gcs(sitl.ports.gcs)
        gcs.wait(lambda: "HEARTBEAT" in gcs.last, 10, "the heartbeat")
        assert upload(gcs, items) == mav.MAV_MISSION_ACCEPTED
        assert upload(gcs, [*items[:1], msn.MissionItem(31000)]) == mav.MAV_MISSION_UNSUPPORTED
        assert param(gcs, "CUT_BAND_M") != 0.1
        gcs.conn.mav.param_set_send(1, 1, b"CUT_BAND_M", 0.1, mav.MAV_PARAM_TYPE_REAL32)
        # the echo of the new value (a late answer to a read before the set says the old one)
        gcs.wait(lambda: gcs.last["PARAM_VALUE"].param_id == "CUT_BAND_M"
                 and abs(gcs.last["PARAM_VALUE"].param_value - 0.1) < 1e-7, 5, "the echo")
        before = param(gcs, "RATE_KP")
        gcs.conn.mav.param_set_send(1, 1, b"RATE_KP", -5.0, mav.MAV_PARAM_TYPE_REAL32)
        gcs.wait(lambda: any("RATE_KP" in t for t in gcs.texts), 5, "the refusal")
        gcs.conn.close()
    finally:
        sitl.close()
    sitl = Sitl(tmp_path / "run2", "--state-dir", str(state))
    try:
        gcs = Gcs(sitl.ports.gcs)
        gcs.wait(lambda: "HEARTBEAT" in gcs.last, 10, "the heartbeat")
        assert abs(param(gcs, "CUT_BAND_M") - 0.1) < 1e-7
        assert param(gcs, "RATE_KP") == before
        gcs.last.pop("MISSION_COUNT", None)
        gcs.wait(lambda: gcs.last["MISSION_COUNT"].count == 3, 5, "the kept mission",
                 each=lambda: gcs.conn.mav.mission_request_list_send(1, 1, 0))
        gcs.last.pop("MISSION_ITEM_INT", None)
        gcs.wait(lambda: gcs.last["MISSION_ITEM_INT"].seq == 1, 5, "item 1",
                 each=lambda: gcs.conn.mav.mission_request_int_send(1, 1, 1, 0))
        it = gcs.last["MISSION_ITEM_INT"]
        assert (it.x, it.y, it.z) == (round(lat * 1e7), round(lon * 1e7), -1.0)
        gcs.conn.close()
    finally:
        sitl.close()
    assert "mission of 3 items from" in next((tmp_path / "run2").glob("*-autopilot.log")
                                              ).read_text()
    (state / "mission.json").write_text("{ damaged")  # a third start: reported, not fatal
    sitl = Sitl(tmp_path / "run3", "--state-dir", str(state))
    try:
        gcs = Gcs(sitl.ports.gcs)
        gcs.wait(lambda: "HEARTBEAT" in gcs.last, 10, "the heartbeat")
        gcs.conn.close()
    finally:
        sitl.close()
    log = next((tmp_path / "run3").glob("*-autopilot.log")).read_text()
    assert "the kept mission is not used" in log and "mission.json" in log
