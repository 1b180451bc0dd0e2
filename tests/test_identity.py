"""The two identities (MAV_IDENTITY, --identity): the mode registry's numbers under each, the
round trip of every mode, AVAILABLE_MODES under px4 with every PX4 mode QGroundControl's PX4
plugin finds by name, PX4's parameter names (aliases of ours, read-only where none of ours
means the same), PX4's version number, and QGroundControl's PX4 actions (SET_MODE checked
by the next heartbeat, NAV_TAKEOFF with an AMSL altitude before the arming, DO_REPOSITION's
go-here and pause, the mission started by a switch to Mission) flown in process. Generic
stays as it was: the same numbers, names, list and version."""

from __future__ import annotations

import math

import pytest
from pymavlink.dialects.v20 import development as mav

from autopilot import paramtable
from autopilot.commander import Commander
from autopilot.link import commands, gcs_link, telemetry
from autopilot.loop import load_values
from autopilot.modes.nav import VehicleState
from hauv import mission as msn
from hauv import modes
from hauv.modes import GENERIC, MODES, PX4
from tests.helpers.flight import Flight

V = load_values()
PX4_V = {**V, "MAV_IDENTITY": 1}

# PX4's custom_mode: main << 16 | sub << 24 (px4_custom_mode.h); what each of ours shows as
PX4_NUMBERS = {"STABILIZE": (7, 0), "ALT_HOLD": (2, 0), "POSHOLD": (3, 0), "GUIDED": (4, 3),
               "AUTO": (4, 4), "RTL": (4, 5), "LAND": (4, 6)}
# the names QGroundControl's PX4 plugin sets by (src/FirmwarePlugin/PX4/PX4FirmwarePlugin.cc:
# takeOffFlightMode, pauseFlightMode and gotoFlightMode, missionFlightMode, rtlFlightMode,
# landFlightMode, stabilizedFlightMode) with PX4's numbers
QGC_BUTTONS = {"Takeoff": (4, 2), "Hold": (4, 3), "Mission": (4, 4), "Return": (4, 5),
               "Land": (4, 6), "Stabilized": (7, 0), "Position": (3, 0), "Altitude": (2, 0)}
# the names QGroundControl gives a mode by its standard mode (src/Vehicle/StandardModes.cc)
QGC_RENAMES = {mav.MAV_STANDARD_MODE_POSITION_HOLD: "Position",
               mav.MAV_STANDARD_MODE_ORBIT: "Orbit", mav.MAV_STANDARD_MODE_CRUISE: "Cruise",
               mav.MAV_STANDARD_MODE_ALTITUDE_HOLD: "Altitude",
               mav.MAV_STANDARD_MODE_SAFE_RECOVERY: "Safe Recovery",
               mav.MAV_STANDARD_MODE_MISSION: "Mission", mav.MAV_STANDARD_MODE_LAND: "Land",
               mav.MAV_STANDARD_MODE_TAKEOFF: "Takeoff"}
# PX4's parameters QGroundControl's PX4 plugin reads without asking whether they exist (a
# missing one is a "parameters missing" dialog): src/AutoPilotPlugins/PX4/ AirframeComponent.cc
# and AirframeComponentSummary.qml, SensorsComponent.cc and Sensors/SensorsComponentSummary.qml,
# PX4RadioComponent.cc and PX4RadioComponentSummary.qml, FlightModesComponent.cc and
# FlightModesComponentSummary.qml, PX4AutoPilotPlugin.cc (prerequisiteSetup), PowerComponent
# (BAT1_*), SafetyComponentSummary.qml; and MAVSDK's PX4 path (takeoff altitude, RTL altitude,
# maximum speed)
QGC_PARAMS = ("SYS_AUTOSTART", "MAV_SYS_ID", "CAL_GYRO0_ID", "CAL_ACC0_ID", "CAL_MAG0_ID",
              "CAL_MAG1_ID", "CAL_MAG2_ID", "SYS_HAS_MAG", "COM_RC_IN_MODE", "RC_MAP_ROLL",
              "RC_MAP_PITCH", "RC_MAP_YAW", "RC_MAP_THROTTLE", "RC_MAP_FLAPS", "RC_MAP_AUX1",
              "RC_MAP_AUX2", "RC_MAP_MODE_SW", "RC_MAP_FLTMODE",
              *(f"COM_FLTMODE{i}" for i in range(1, 7)), "BAT1_N_CELLS", "BAT1_V_CHARGED",
              "BAT1_V_EMPTY", "RTL_RETURN_ALT", "RTL_DESCEND_ALT", "RTL_LAND_DELAY",
              "COM_RC_LOSS_T", "COM_LOW_BAT_ACT", "NAV_RCL_ACT", "NAV_DLL_ACT",
              "MIS_TAKEOFF_ALT", "MPC_XY_VEL_MAX", "MPC_XY_CRUISE")


def st(t=10.0, n=5.0, e=5.0, h=1.5) -> VehicleState:
    """A state over open water (h < 0: under it)."""
    return VehicleState(t, (n, e), (0.0, 0.0), h, 0.0, 0.0, 0.0, True, 5.0)


@pytest.mark.parametrize("ident", [GENERIC, PX4])
def test_every_mode_round_trips_through_its_custom_mode(ident):
    seen = set()
    for m in MODES:
        number = modes.custom_mode(m, ident)
        f = modes.decode(number, ident)
        assert f is not None and f.mode == m.name and f.custom_mode == number
        assert number not in seen
        seen.add(number)
    assert len(modes.faces(ident)) == len(MODES) + (ident == PX4)  # PX4's Takeoff besides
    if ident == PX4:  # GUIDED on a takeoff's climb shows as PX4's Takeoff, and is GUIDED
        guided = modes.BY_NAME["GUIDED"]
        f = modes.decode(modes.custom_mode(guided, PX4, taking_off=True), PX4)
        assert f is not None and (f.name, f.mode, f.takeoff) == ("Takeoff", "GUIDED", True)


def test_generic_numbers_are_the_registrys_and_px4_numbers_are_px4s():
    for m in MODES:
        assert modes.custom_mode(m, GENERIC) == m.number
        assert modes.custom_mode(m, GENERIC, taking_off=True) == m.number
    for name, (main, sub) in PX4_NUMBERS.items():
        assert modes.custom_mode(modes.BY_NAME[name], PX4) == main << 16 | sub << 24
    for name in ("DEPTH_HOLD", "CRUISE", "SURFACE", "DIVE", "BREACH"):  # main modes PX4 has
        main, sub = modes.px4_main_sub(modes.custom_mode(modes.BY_NAME[name], PX4))  # not
        assert main >= 20 and sub == 0  # (nor AUTO sub modes, which QGC < 5.1.3 may hide)
    assert modes.px4_main_sub(modes.px4_custom_mode(4, 6)) == (4, 6)
    assert modes.identity(0) == GENERIC and modes.identity(1) == PX4
    assert modes.identity("PX4") == PX4
    with pytest.raises(ValueError, match="generic, px4"):
        modes.identity(2)


def test_available_modes_under_px4_hold_every_mode_qgcs_px4_plugin_sets_by_name():
    msgs = telemetry.available_modes(0, PX4)
    assert [m.mode_index for m in msgs] == list(range(1, len(msgs) + 1))
    assert {m.number_modes for m in msgs} == {len(msgs)}
    shown = {}  # QGC's name (renamed by the standard mode) -> custom_mode
    for m in msgs:
        name = QGC_RENAMES.get(m.standard_mode, m.mode_name)
        assert name not in shown  # QGC would make "Altitude (1)" of a second Altitude
        shown[name] = m.custom_mode
    for name, (main, sub) in QGC_BUTTONS.items():
        assert shown.get(name) == modes.px4_custom_mode(main, sub), name
    assert "Safe Recovery" not in shown  # QGC's Return button looks for "Return"
    water = {modes.decode(n, PX4).mode for n in shown.values()} - set(PX4_NUMBERS)
    assert water == {"DEPTH_HOLD", "CRUISE", "SURFACE", "DIVE", "BREACH"}


def test_generic_available_modes_and_version_are_as_before():
    got = [(m.mode_index, m.mode_name, m.custom_mode, m.standard_mode)
           for m in telemetry.available_modes(0)]
    std = mav.MAV_STANDARD_MODE_NON_STANDARD
    assert got == [
        (1, "STABILIZE", 0, std), (2, "ALT_HOLD", 2, mav.MAV_STANDARD_MODE_ALTITUDE_HOLD),
        (3, "AUTO", 3, mav.MAV_STANDARD_MODE_MISSION), (4, "GUIDED", 4, std),
        (5, "RTL", 6, mav.MAV_STANDARD_MODE_SAFE_RECOVERY),
        (6, "LAND", 9, mav.MAV_STANDARD_MODE_LAND),
        (7, "POSHOLD", 16, mav.MAV_STANDARD_MODE_POSITION_HOLD),
        (8, "DEPTH_HOLD", 30, mav.MAV_STANDARD_MODE_ALTITUDE_HOLD),
        (9, "CRUISE", 31, mav.MAV_STANDARD_MODE_CRUISE), (10, "SURFACE", 32, std),
        (11, "DIVE", 33, std), (12, "BREACH", 34, std)]
    f = Flight()
    assert f.link.autopilot_version().flight_sw_version == 0x00010000
    f.link.heartbeat()
    (hb,) = f.of("HEARTBEAT")
    assert (hb.autopilot, hb.custom_mode) == (mav.MAV_AUTOPILOT_GENERIC, 4)


def test_px4_version_and_heartbeat():
    f = Flight({"MAV_IDENTITY": 1})
    v = f.link.autopilot_version().flight_sw_version
    assert v == 1 << 24 | 15 << 16 | 0 << 8 | mav.FIRMWARE_VERSION_TYPE_DEV
    assert (v >> 24 & 0xFF, v >> 16 & 0xFF, v >> 8 & 0xFF) >= (1, 4, 1)  # QGC warns below
    f.link.heartbeat()
    (hb,) = f.of("HEARTBEAT")
    assert (hb.autopilot, hb.custom_mode) == (mav.MAV_AUTOPILOT_PX4, modes.px4_custom_mode(4, 3))


def test_px4_names_are_served_as_aliases_and_read_only_names_under_px4_only():
    generic, px4 = paramtable.load(), paramtable.load({"MAV_IDENTITY": 1})
    assert generic.identity == GENERIC and px4.identity == PX4
    assert px4.names[:len(generic)] == generic.names  # ours first, in the same order
    for name in QGC_PARAMS:
        assert name in px4.decls, name
        assert len(name) <= 16
        assert name == "MAV_SYS_ID" or name not in generic.decls, name
    assert len(set(px4.names)) == len(px4.names)
    # an alias is one value: a set of either sets it, with our bounds; the kept set is ours
    assert px4.value("MIS_TAKEOFF_ALT") == px4.value("TKOFF_ALT_M") == V["TKOFF_ALT_M"]
    assert px4.set("MIS_TAKEOFF_ALT", 2.5) == (True, "")
    assert px4.values["TKOFF_ALT_M"] == 2.5 and px4.changed() == {"TKOFF_ALT_M": 2.5}
    assert px4.set("TKOFF_ALT_M", 3.0)[0] and px4.value("MIS_TAKEOFF_ALT") == 3.0
    ok, why = px4.set("MIS_TAKEOFF_ALT", 1000.0)
    assert not ok and why.startswith("MIS_TAKEOFF_ALT (TKOFF_ALT_M): ") and "100" in why
    d = px4.declaration("RTL_RETURN_ALT")
    assert (d.name, d.unit, d.max) == ("RTL_RETURN_ALT", "m", px4.decls["RTL_ALT_M"].max)
    # read-only: PX4's own, a vehicle value's alias, a shown one
    for name, value in (("SYS_AUTOSTART", 1.0), ("BAT1_N_CELLS", 3.0),
                        ("RTL_DESCEND_ALT", 5.0), ("COM_RC_IN_MODE", 0.0)):
        before = px4.value(name)
        ok, why = px4.set(name, value)
        assert not ok and "read-only" in why and px4.value(name) == before, name
    assert px4.value("COM_RC_IN_MODE") == 1.0  # MAVLink input only: no radio setup asked for
    assert px4.value("SYS_AUTOSTART") != 0 and px4.value("CAL_ACC0_ID") != 0
    assert px4.value("BAT1_N_CELLS") == V["battery_cells"]
    # made of ours at each read
    assert px4.value("NAV_DLL_ACT") == 0.0  # FS_GCS_ENABLE 0
    assert px4.set("FS_GCS_ENABLE", 1)[0] and px4.value("NAV_DLL_ACT") == 2.0  # RTL: Return
    assert px4.set("FS_GCS_ACTION", 2)[0] and px4.value("NAV_DLL_ACT") == 3.0  # LAND: Land
    assert px4.value("COM_LOW_BAT_ACT") == 3.0  # RTL at low, LAND at critical
    assert 4.0 < px4.value("BAT1_V_CHARGED") <= 4.35 and 3.0 < px4.value("BAT1_V_EMPTY") < 3.6
    # a table remade of a px4 table's values (the loop's load_values) is px4 again
    assert paramtable.as_table(dict(px4.values)).identity == PX4


def test_px4_mode_requests():
    c = Commander(PX4_V)
    c.update(st(h=0.23), ready=True)
    assert c.params.identity == PX4
    base = mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    for name, (main, sub) in PX4_NUMBERS.items():  # DO_SET_MODE: PX4's main and sub mode
        if name in ("AUTO", "LAND", "RTL"):
            continue
        result, why = commands.command(c, st(h=0.23), mav.MAV_CMD_DO_SET_MODE,
                                       [base, main, sub, 0, 0, 0, 0])
        assert result == mav.MAV_RESULT_ACCEPTED and c.mode.name == name, why
    # SET_MODE: PX4's custom_mode; NaN sub mode (MAVSDK's unused) is none
    assert commands.set_mode(c, st(h=0.23), base, modes.px4_custom_mode(3))[0] == 0
    assert c.mode.name == "POSHOLD"
    assert commands.command(c, st(h=0.23), mav.MAV_CMD_DO_SET_MODE,
                            [base, 7, math.nan, 0, 0, 0, 0])[0] == 0 and c.mode.name == "STABILIZE"
    result, why = commands.set_mode(c, st(h=0.23), base, modes.px4_custom_mode(4, 9))
    assert result == mav.MAV_RESULT_DENIED and why == "Mode: no PX4 mode 4.9 here"
    assert commands.set_mode(c, st(h=0.23), base, 4)[0] == mav.MAV_RESULT_DENIED  # generic's
    # under water, PX4's Hold is GUIDED too (the mode asked for is the mode shown)
    w = st(h=-1.0)
    assert c.set_mode("DEPTH_HOLD", w).ok
    assert commands.command(c, w, mav.MAV_CMD_DO_SET_MODE, [base, 4, 3, 0, 0, 0, 0])[0] == 0
    assert c.mode.name == "GUIDED"
    assert commands.command(c, w, mav.MAV_CMD_DO_SET_MODE, [base, 20, 0, 0, 0, 0, 0])[0] == 0
    assert c.mode.name == "DEPTH_HOLD"
    # generic keeps its PX4-style hold: DEPTH_HOLD under water
    g = Commander(V)
    g.update(st(h=0.23), ready=True)
    assert commands.command(g, w, mav.MAV_CMD_DO_SET_MODE, [base, 4, 3, 0, 0, 0, 0])[0] == 0
    assert g.mode.name == "DEPTH_HOLD"


def test_px4_takeoff_before_the_arming_and_with_no_altitude():
    c = Commander(PX4_V)
    ground = st(h=0.23)
    c.update(ground, ready=True)
    surface = c.site.surface_alt_amsl_m
    assert c.set_mode("POSHOLD", ground).ok
    # QGroundControl's takeoff: NAV_TAKEOFF (AMSL) disarmed, then the arming
    result, why = commands.command(c, ground, mav.MAV_CMD_NAV_TAKEOFF,
                                   [-1, 0, 0, math.nan, math.nan, math.nan, surface + 2.0])
    assert result == mav.MAV_RESULT_ACCEPTED, why
    assert c.mode.name == "GUIDED" and c.taking_off and not c.armed
    assert c.arm(ground).ok and c.guided_target == (pytest.approx(math.nan, nan_ok=True),) * 2 + (
        pytest.approx(2.0),)
    assert c.taking_off
    nav = c.update(ground, ready=True)
    assert not c.landed and nav.height_m is not None
    # an AMSL altitude below the surface is refused, saying where the surface is
    assert c.disarm(ground, force=True).ok and not c.taking_off
    result, why = commands.command(c, ground, mav.MAV_CMD_NAV_TAKEOFF, [0] * 6 + [2.0])
    assert result == mav.MAV_RESULT_DENIED and f"surface is at {surface:g} m" in why
    # MAVSDK's: armed, no altitude: MIS_TAKEOFF_ALT (TKOFF_ALT_M)
    assert c.params.set("MIS_TAKEOFF_ALT", 2.5)[0]
    assert c.arm(ground).ok
    assert commands.command(c, ground, mav.MAV_CMD_NAV_TAKEOFF, [math.nan] * 7)[0] == 0
    assert c.guided_target[2] == 2.5 and c.taking_off
    # a switch to Hold on the climb stops it where it is
    up = st(h=1.0)
    c.update(up, ready=True)
    assert commands.switch(c, up, modes.px4_custom_mode(4, 3))[0] == 0
    assert not c.taking_off and c.guided_target[2] == 1.0
    # generic: NAV_TAKEOFF disarmed is refused as before, its altitude above the surface
    g = Commander(V)
    g.update(ground, ready=True)
    assert commands.command(g, ground, mav.MAV_CMD_NAV_TAKEOFF, [0] * 6 + [1.5]) == (
        mav.MAV_RESULT_DENIED, "Takeoff: not armed")


def heartbeats(f: Flight) -> list[int]:
    out = [m.custom_mode for m in f.of("HEARTBEAT")]
    f.sent.clear()
    return out


def test_qgcs_px4_actions_fly_in_process():
    """QGroundControl's PX4 plugin as it drives a vehicle: modes by SET_MODE, checked against
    the next heartbeat (sent at once, no ack waited on); takeoff by NAV_TAKEOFF with an AMSL
    altitude, then the arming; go here and pause by DO_REPOSITION with the change-mode flag;
    start mission by a switch to Mission, then the arming; Return and Land by their modes."""
    f = Flight({"MAV_IDENTITY": 1})
    f.boot()
    site = f.c.site
    cm = modes.px4_custom_mode
    base = mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    f.sent.clear()

    def set_mode(main: int, sub: int = 0) -> int:
        f.send(f.g.set_mode_encode(1, base, cm(main, sub)))
        return heartbeats(f)[-1]  # the heartbeat came at once

    assert set_mode(3) == cm(3)  # Position
    # takeoff: NAV_TAKEOFF, AMSL, disarmed: it waits for the arming, showing Takeoff
    f.send(f.g.command_long_encode(1, 1, mav.MAV_CMD_NAV_TAKEOFF, 0, -1, 0, 0, math.nan,
                                   math.nan, math.nan, site.surface_alt_amsl_m + 2.0))
    assert f.of("COMMAND_ACK")[-1].result == mav.MAV_RESULT_ACCEPTED
    assert heartbeats(f)[-1] == cm(4, 2)
    f.send(f.g.command_long_encode(1, 1, mav.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0,
                                   0, 0))
    assert f.run(20.0, lambda: f.height > 1.5)
    assert cm(4, 2) in heartbeats(f)  # climbing: Takeoff
    assert f.run(20.0, lambda: f.link._seen_state[1] == cm(4, 3))  # up: Hold
    assert abs(f.height - 2.0) < 0.3
    # go here (DO_REPOSITION, AMSL, change-mode flag) and pause (all NaN)
    lat, lon = msn.from_local(3.0, 0.0, site)
    f.send(f.g.command_int_encode(1, 1, mav.MAV_FRAME_GLOBAL, mav.MAV_CMD_DO_REPOSITION, 0, 0,
                                  -1, mav.MAV_DO_REPOSITION_FLAGS_CHANGE_MODE, 0, math.nan,
                                  round(lat * 1e7), round(lon * 1e7),
                                  site.surface_alt_amsl_m + 2.0))
    assert f.of("COMMAND_ACK")[-1].result == mav.MAV_RESULT_ACCEPTED
    assert f.run(10.0, lambda: f.pos[0] > 1.0)
    f.send(f.g.command_long_encode(1, 1, mav.MAV_CMD_DO_REPOSITION, 0, -1,
                                   mav.MAV_DO_REPOSITION_FLAGS_CHANGE_MODE, 0, math.nan,
                                   math.nan, math.nan, math.nan))
    assert f.of("COMMAND_ACK")[-1].result == mav.MAV_RESULT_ACCEPTED
    held = f.c.guided_target
    assert held is not None and math.isnan(held[0]) and heartbeats(f)[-1] == cm(4, 3)
    # Return, then Land over the pad
    assert set_mode(4, 5) == cm(4, 5) and f.c.mode.name == "RTL"
    assert f.run(20.0, lambda: math.hypot(*f.pos) < 0.3)
    assert set_mode(4, 6) == cm(4, 6) and f.c.mode.name == "LAND"
    assert f.run(30.0, lambda: not f.c.armed) and f.height > 0.0
    # start mission: a switch to Mission, then the arming
    lat, lon = msn.from_local(2.0, 0.0, site)
    f.c.set_mission(msn.Mission([
        msn.MissionItem(msn.NAV_TAKEOFF, 3, alt_m=1.5),
        msn.MissionItem(msn.NAV_WAYPOINT, 3, lat_deg=lat, lon_deg=lon, alt_m=1.5),
        msn.MissionItem(msn.NAV_RETURN_TO_LAUNCH, 2)]))
    assert set_mode(4, 4) == cm(4, 4) and not f.c.armed
    f.send(f.g.command_long_encode(1, 1, mav.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0,
                                   0, 0))
    assert f.run(20.0, lambda: f.height > 1.0) and f.c.mode.name == "AUTO"
    assert f.run(1.5, lambda: bool(f.of("CURRENT_MODE")))  # with EXTENDED_SYS_STATE, 1 Hz
    current = f.of("CURRENT_MODE")[-1]
    assert current.custom_mode == cm(4, 4)
    assert current.standard_mode == mav.MAV_STANDARD_MODE_MISSION


def test_mission_start_command_and_standard_modes_under_px4():
    c = Commander(PX4_V)
    ground = st(h=0.23)
    c.update(ground, ready=True)
    site = c.site
    lat, lon = msn.from_local(2.0, 0.0, site)
    assert c.set_mission(msn.Mission([
        msn.MissionItem(msn.NAV_TAKEOFF, 3, alt_m=1.5),
        msn.MissionItem(msn.NAV_WAYPOINT, 3, lat_deg=lat, lon_deg=lon, alt_m=1.5)])).ok
    assert commands.command(c, ground, mav.MAV_CMD_MISSION_START, [0] * 7)[0] == 0
    assert c.armed and c.mode.name == "AUTO"
    # DO_SET_STANDARD_MODE: the registry's standard modes, and TAKEOFF as PX4's Takeoff
    f = telemetry.mode_by_standard(mav.MAV_STANDARD_MODE_SAFE_RECOVERY, False, PX4)
    assert f is not None and f.name == "Return" and f.mode == "RTL"
    f = telemetry.mode_by_standard(mav.MAV_STANDARD_MODE_ALTITUDE_HOLD, True, PX4)
    assert f is not None and f.mode == "DEPTH_HOLD"
    f = telemetry.mode_by_standard(mav.MAV_STANDARD_MODE_TAKEOFF, False, PX4)
    assert f is not None and f.takeoff
    assert telemetry.mode_by_standard(mav.MAV_STANDARD_MODE_TAKEOFF, False) is None


def test_ground_stations_decode_both_identities():
    for m in MODES:
        assert modes.name_of(m.number, mav.MAV_AUTOPILOT_GENERIC) == m.name
        assert modes.name_of(modes.custom_mode(m, PX4), mav.MAV_AUTOPILOT_PX4) == m.name
    assert modes.name_of(modes.px4_custom_mode(4, 2), mav.MAV_AUTOPILOT_PX4) == "GUIDED"
    assert modes.name_of(4, mav.MAV_AUTOPILOT_PX4) is None
    assert modes.name_of(modes.px4_custom_mode(4, 3), mav.MAV_AUTOPILOT_GENERIC) is None
    assert gcs_link.sw_version(1, 15, 0) == 0x010F0000


def test_a_set_of_an_alias_is_echoed_under_both_names():
    """A ground station showing TKOFF_ALT_M sees a set of MIS_TAKEOFF_ALT, and the other way
    round; generic echoes the one name, as before."""
    for params, names in (({"MAV_IDENTITY": 1}, {"MIS_TAKEOFF_ALT", "TKOFF_ALT_M"}),
                          ({}, {"TKOFF_ALT_M"})):
        f = Flight(params)
        f.link.params._send = f.link._send  # the parameter service's sends recorded too
        for sent in sorted(names):
            f.sent.clear()
            f.send(f.g.param_set_encode(1, 1, sent.encode(), 2.5, mav.MAV_PARAM_TYPE_REAL32))
            echoed = {m.param_id: m.param_value for m in f.of("PARAM_VALUE")}
            assert echoed == dict.fromkeys(names, 2.5), (params, sent)
        f.sent.clear()  # a refused set is echoed to its sender only, under its own name
        f.send(f.g.param_set_encode(1, 1, b"TKOFF_ALT_M", 1e6, mav.MAV_PARAM_TYPE_REAL32))
        assert [m.param_id for m in f.of("PARAM_VALUE")] == ["TKOFF_ALT_M"]
