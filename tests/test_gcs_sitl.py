"""The ground-station link of the running SITL (`hauv-sitl`, both processes, lockstep as fast as
it goes), from a pymavlink GCS on the GCS port: QGroundControl's connect sequence answered
step by step, and a mission uploaded over MAVLink and flown in AUTO to the landing; every
command acked within 0.5 s of wall time."""

import math

import pytest
from pymavlink.dialects.v20 import development as mav

from autopilot import paramtable
from autopilot.loop import load_values
from hauv import mission as msn
from hauv.modes import MODES
from sim.truthlog import read
from tests.helpers.sitlproc import Sitl
from tests.helpers.udpgcs import Gcs, upload

pytestmark = pytest.mark.sitl

ACK_LIMIT_S = 0.5


@pytest.fixture
def sitl(tmp_path):
    mission = tmp_path / "two.yaml"
    mission.write_text("mission:\n  - takeoff: {alt: 1.5}\n  - rtl: {}\n")
    s = Sitl(tmp_path / "logs", "--mission", str(mission), speedup=0)
    s.lines.expect(r"uploaded 2 items", 30)  # hauv-sitl's own upload, over MAVLink
    yield s
    s.close()


def test_qgc_connect_sequence_is_answered_step_by_step(sitl):
    gcs = Gcs(sitl.ports.gcs, keep=("AVAILABLE_MODES", "PARAM_VALUE", "MISSION_ITEM_INT",
                                    "MISSION_COUNT", "COMMAND_ACK"))
    gcs.wait(lambda: gcs.last["HEARTBEAT"].get_srcComponent() == 1, 10, "the heartbeat")
    hb = gcs.last["HEARTBEAT"]
    assert (hb.type, hb.autopilot) == (mav.MAV_TYPE_OCTOROTOR, mav.MAV_AUTOPILOT_GENERIC)
    assert hb.base_mode & mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED and hb.get_srcSystem() == 1
    gcs.conn.mav.heartbeat_send(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, 0)

    gcs.command(mav.MAV_CMD_REQUEST_MESSAGE, mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION)
    gcs.wait(lambda: "AUTOPILOT_VERSION" in gcs.last, 2, "AUTOPILOT_VERSION")
    caps = gcs.last["AUTOPILOT_VERSION"].capabilities
    for cap in ("MISSION_INT", "COMMAND_INT", "MAVLINK2", "PARAM_FLOAT",
                "SET_POSITION_TARGET_LOCAL_NED", "SET_POSITION_TARGET_GLOBAL_INT"):
        assert caps & getattr(mav, f"MAV_PROTOCOL_CAPABILITY_{cap}"), cap
    assert not caps & mav.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE  # only what is real
    # QGC asks for PROTOCOL_VERSION (300) next; not in pymavlink's dialects: UNSUPPORTED
    gcs.command(mav.MAV_CMD_REQUEST_MESSAGE, 300, want=mav.MAV_RESULT_UNSUPPORTED)

    gcs.command(mav.MAV_CMD_REQUEST_MESSAGE, mav.MAVLINK_MSG_ID_AVAILABLE_MODES, 0)
    gcs.wait(lambda: len(gcs.all["AVAILABLE_MODES"]) >= len(MODES), 2, "AVAILABLE_MODES")
    modes = gcs.all["AVAILABLE_MODES"]
    assert sorted(m.mode_index for m in modes) == list(range(1, len(MODES) + 1))
    assert {m.mode_name: m.custom_mode for m in modes} == {m.name: m.number for m in MODES}
    assert all(m.number_modes == len(MODES) for m in modes)

    n = len(paramtable.load())  # the autopilot's and the read-only CA_ROTOR_COUNT
    gcs.conn.mav.param_request_list_send(1, 1)
    gcs.wait(lambda: len({p.param_index for p in gcs.all["PARAM_VALUE"]}) == n, 10,
             "every parameter")
    got = gcs.all["PARAM_VALUE"]
    assert {p.param_count for p in got} == {n}
    assert {p.param_type for p in got} == {mav.MAV_PARAM_TYPE_REAL32}
    assert sorted({p.param_index for p in got}) == list(range(n))

    for mission_type, want in ((mav.MAV_MISSION_TYPE_MISSION, 2),
                               (mav.MAV_MISSION_TYPE_FENCE, 0), (mav.MAV_MISSION_TYPE_RALLY, 0)):
        gcs.all["MISSION_COUNT"].clear()
        gcs.conn.mav.mission_request_list_send(1, 1, mission_type)
        gcs.wait(lambda: gcs.all["MISSION_COUNT"], 2, f"MISSION_COUNT of type {mission_type}")
        count = gcs.all["MISSION_COUNT"][-1]
        assert (count.count, count.mission_type) == (want, mission_type)
    for seq in range(2):
        gcs.conn.mav.mission_request_int_send(1, 1, seq, 0)
        gcs.wait(lambda s=seq: any(m.seq == s for m in gcs.all["MISSION_ITEM_INT"]), 2,
                 f"item {seq}")
    cmds = [m.command for m in sorted(gcs.all["MISSION_ITEM_INT"], key=lambda m: m.seq)]
    assert cmds == [msn.NAV_TAKEOFF, msn.NAV_RETURN_TO_LAUNCH]
    gcs.conn.mav.mission_ack_send(1, 1, mav.MAV_MISSION_ACCEPTED, 0)

    gcs.command(mav.MAV_CMD_REQUEST_MESSAGE, mav.MAVLINK_MSG_ID_HOME_POSITION)
    gcs.wait(lambda: "HOME_POSITION" in gcs.last, 2, "HOME_POSITION")
    site = msn.site_from_values(load_values())
    assert gcs.last["HOME_POSITION"].latitude == round(site.home_lat_deg * 1e7)
    for stream in ("SYS_STATUS", "ATTITUDE", "GLOBAL_POSITION_INT", "EXTENDED_SYS_STATE",
                   "MISSION_CURRENT", "CURRENT_MODE", "BATTERY_STATUS"):
        gcs.wait(lambda s=stream: s in gcs.last, 5, stream)
    assert max(gcs.ack_s) < ACK_LIMIT_S, gcs.ack_s
    # a second ground station at once, on the API port: its own answers, the first keeps its
    api = Gcs(sitl.ports.api)
    api.wait(lambda: "HEARTBEAT" in api.last, 5, "the heartbeat on the API port")
    gcs.last.pop("COMMAND_ACK", None)
    api.command(mav.MAV_CMD_REQUEST_MESSAGE, mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION)
    gcs.pump(0.3)
    assert "COMMAND_ACK" not in gcs.last  # the ack went to the one that asked
    gcs.command(mav.MAV_CMD_RUN_PREARM_CHECKS)
    assert max(api.ack_s + gcs.ack_s) < ACK_LIMIT_S


def test_a_mission_uploaded_over_mavlink_is_what_auto_flies(sitl):
    gcs = Gcs(sitl.ports.gcs, keep=("MISSION_ITEM_REACHED",))
    gcs.wait(lambda: "HEARTBEAT" in gcs.last and "ATTITUDE" in gcs.last, 10, "telemetry")
    site = msn.site_from_values(load_values())
    lat, lon = msn.from_local(5.0, 0.0, site)
    rel = msn.FRAME_GLOBAL_RELATIVE_ALT_INT
    items = [msn.MissionItem(msn.NAV_TAKEOFF, rel, alt_m=1.2),
             msn.MissionItem(msn.NAV_WAYPOINT, rel, lat_deg=lat, lon_deg=lon, alt_m=1.0),
             msn.MissionItem(msn.NAV_WAYPOINT, rel, lat_deg=lat, lon_deg=lon, alt_m=-1.0),
             msn.MissionItem(msn.NAV_LOITER_TIME, rel, 2.0, lat_deg=lat, lon_deg=lon,
                             alt_m=-1.0),
             msn.MissionItem(msn.NAV_WAYPOINT, rel, lat_deg=lat, lon_deg=lon, alt_m=1.2),
             msn.MissionItem(msn.NAV_RETURN_TO_LAUNCH, rel)]
    bad = [*items[:2], msn.MissionItem(31000, rel)]  # refused: the loaded mission stays
    assert upload(gcs, bad) == mav.MAV_MISSION_UNSUPPORTED
    assert upload(gcs, items) == mav.MAV_MISSION_ACCEPTED
    gcs.wait(lambda: gcs.last["MISSION_CURRENT"].total == len(items), 5, "the new total")
    gcs.wait_armable()  # the estimator settles in sim time, which a loaded machine slows
    gcs.command(mav.MAV_CMD_MISSION_START)
    t0 = gcs.t()
    deepest = [0.0]

    def track() -> None:
        if "LOCAL_POSITION_NED" in gcs.last:
            deepest[0] = max(deepest[0], gcs.last["LOCAL_POSITION_NED"].z)

    gcs.wait(lambda: gcs.t() > t0 + 2 and not gcs.armed(), 240, "the landing", each=track)
    reached = [m.seq for m in gcs.all["MISSION_ITEM_REACHED"]]
    assert reached == list(range(len(items))), reached
    gcs.wait(lambda: gcs.last["MISSION_CURRENT"].mission_state
             == mav.MISSION_STATE_COMPLETE, 5, "mission complete")
    print(f"reached {reached}, deepest {deepest[0]:.2f} m, landed at t={gcs.t():.1f} s, "
          f"acks {max(gcs.ack_s):.3f} s at most")
    assert deepest[0] == pytest.approx(1.0, abs=0.2)  # it went to the depth of items 2-3
    assert "Mission: 6 items" in "\n".join(gcs.texts)
    assert max(gcs.ack_s) < ACK_LIMIT_S, gcs.ack_s
    sitl.close()
    log = read(next(sitl.log_dir.glob("*-truth.csv")))
    assert math.hypot(log["n_m"][-1], log["e_m"][-1]) < 1.0  # home, on the pad
