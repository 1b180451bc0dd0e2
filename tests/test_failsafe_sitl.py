"""Each failsafe triggered in a lockstep SITL flight (simulator core, autopilot and its GCS
link in process, seeded) and its action checked on the simulator's truth; and what a ground
station is told: the STATUSTEXT, HEARTBEAT system_status and the SYS_STATUS health bit."""

import math

import pytest
from pymavlink.dialects.v20 import development as mav

from autopilot import failsafe as fs
from autopilot.modes.nav import PilotInput
from tests.helpers.flight import Flight

pytestmark = pytest.mark.sitl  # flies the sim and the autopilot

BATTERY = mav.MAV_SYS_STATUS_SENSOR_BATTERY
FENCE = mav.MAV_SYS_STATUS_GEOFENCE
AHRS = mav.MAV_SYS_STATUS_AHRS
Z_CONTROL = mav.MAV_SYS_STATUS_SENSOR_Z_ALTITUDE_CONTROL


def landed_home(f: Flight) -> None:
    assert not f.c.armed, f.texts()[-6:]
    assert math.hypot(*f.pos) < 1.0 and 0.2 < f.height < 0.3  # standing on the pad


def dive(f: Flight, depth_m: float = 1.0) -> None:
    f.takeoff(1.5)
    f.goto(4.0, 0.0, 1.5)
    f.goto(4.0, 0.0, -depth_m, within_s=30.0)


def reported(f: Flight, text: str, severity: int, status: int, bit: int | None) -> None:
    assert f.said(text)[0] == severity
    f.run(0.005)  # the HEARTBEAT goes on the next telemetry frame (the even ones)
    assert f.system_status() == status
    if bit is not None:
        assert not f.healthy(bit)


def test_battery_low_in_the_air_returns_and_lands():
    f = Flight()
    f.takeoff(1.5)
    f.goto(3.0, 2.0, 1.5)
    f.param("BATT_LOW_V", 16.9)  # over a full pack (16.8 V): low after BATT_LOW_S
    assert f.run(8.0, lambda: f.c.mode.name == "RTL")
    reported(f, "Failsafe: battery low", fs.WARNING, mav.MAV_STATE_CRITICAL, BATTERY)
    assert f.run(40.0, lambda: not f.c.armed)
    landed_home(f)
    assert f.c.prearm_failures()[0].startswith("battery low")  # no new flight on it


def test_battery_low_under_water_surfaces_first_then_returns():
    f = Flight()
    dive(f)
    f.param("BATT_LOW_V", 16.9)
    assert f.run(8.0, lambda: f.c.mode.name == "RTL")
    n0 = f.pos[0]
    assert f.run(20.0, lambda: f.height > 0.6)  # breached ...
    assert abs(f.pos[0] - n0) < 0.5  # ... where it was: straight up, then home
    assert f.run(40.0, lambda: not f.c.armed)
    landed_home(f)


def test_battery_critical_under_water_holds_at_the_surface():
    f = Flight()
    dive(f)
    f.param("BATT_CRT_V", 16.9)
    assert f.run(8.0, lambda: f.c.mode.name == "SURFACE")
    reported(f, "Failsafe: battery critical", fs.EMERGENCY, mav.MAV_STATE_EMERGENCY, BATTERY)
    f.run(6.0)
    assert f.c.armed and -0.45 < f.height < -0.15  # SURFACE_DEPTH_M: rotors wet, not cut


def sticks(f: Flight, throttle: float, until, within_s: float) -> bool:
    """The pilot's throttle stick held (MANUAL_CONTROL every 0.1 s) until until() holds."""
    end = f.t + within_s
    while f.t < end:
        f.c.manual(PilotInput(f.t, throttle=throttle))
        if f.run(0.1, until):
            return True
    return False


def test_altitude_fence_turns_a_climbing_pilot_back_home():
    f = Flight({"FENCE_ALT_M": 3.0})
    f.takeoff(1.5)
    refused = f.c.goto(2.0, 0.0, 5.0, f.ap.state)
    assert not refused.ok and "altitude fence" in refused.reason  # a target beyond it
    assert f.c.set_mode("POSHOLD", f.ap.state).ok
    assert sticks(f, 1.0, lambda: f.c.mode.name == "RTL", 10.0)  # full throttle up
    reported(f, "Failsafe: altitude fence breached", fs.CRITICAL, mav.MAV_STATE_CRITICAL,
             FENCE)
    highest = [f.height]
    assert f.run(40.0, lambda: highest.append(f.height) or not f.c.armed)
    assert max(highest) < 3.5  # turned back at the fence, flew home below it
    landed_home(f)
    assert f.healthy(FENCE) and fs.FENCE_ALT not in f.ap.failsafes.active


def test_depth_fence_brings_a_sinking_pilot_back_through_the_surface():
    f = Flight({"FENCE_DEPTH_M": 1.2, "DIVE_DEPTH_M": 0.8})
    dive(f, 0.6)
    assert f.c.set_mode("DEPTH_HOLD", f.ap.state).ok
    assert sticks(f, 0.0, lambda: f.c.mode.name == "RTL", 20.0)  # throttle down: sinking
    reported(f, "Failsafe: depth fence breached", fs.CRITICAL, mav.MAV_STATE_CRITICAL, FENCE)
    assert f.height > -1.6
    assert f.run(60.0, lambda: not f.c.armed)
    landed_home(f)


def test_a_stuck_dive_goes_back_up_into_the_air():
    # without the cut the vehicle bounces off the water (on most noise draws: this one does)
    f = Flight({"CUT_ENABLE": 0}, seed=2)
    f.takeoff(1.5)
    f.goto(4.0, 0.0, 1.5)
    assert f.c.goto(4.0, 0.0, -1.0, f.ap.state).ok
    assert f.run(30.0, lambda: f.c.mode.name == "BREACH")
    reported(f, "Failsafe: surface crossing not done in 4 s", fs.CRITICAL,
             mav.MAV_STATE_CRITICAL, Z_CONTROL)
    assert f.run(10.0, lambda: f.c.mode.name == "POSHOLD")
    assert f.height > 1.2 and not any(f.ap.wet)


def test_a_stuck_breach_goes_back_down_into_the_water():
    # a weak vehicle: its ESCs' 4 A hover it on eight rotors, but the upper four alone (the
    # lower ones cut at the surface) cannot pull the hull out of the water
    f = Flight(sim={"motor_current_max_a": 4.0})
    dive(f)
    assert f.c.goto(4.0, 0.0, 1.5, f.ap.state).ok
    assert f.run(30.0, lambda: f.c.mode.name == "DIVE")
    f.said("back down into the water")
    assert f.run(15.0, lambda: f.c.mode.name == "DEPTH_HOLD")
    assert f.height < -1.0 and all(f.ap.wet) and f.c.armed


def test_gps_glitch_is_estimator_divergence_and_lands_level():
    f = Flight(sim={"gps_glitch_s": 8.0, "gps_glitch_n_m": 25.0})  # as SIM_GPS_GLITCH
    f.takeoff(1.5)
    assert f.run(10.0, lambda: f.c.mode.name == "LAND")
    assert 8.9 < f.t < 9.5  # FS_EKF_S after the glitch
    reported(f, "Failsafe: estimator diverged: GPS refused", fs.CRITICAL,
             mav.MAV_STATE_CRITICAL, AHRS)
    assert f.run(15.0, lambda: not f.c.armed)
    assert math.hypot(*f.pos) < 1.0 and 0.2 < f.height < 0.3  # on the pad, not 25 m away


def test_ground_station_lost_in_the_air_returns():
    f = Flight({"FS_GCS_ENABLE": 1})
    f.gcs_heartbeat = True
    f.takeoff(1.5)
    f.goto(3.0, 0.0, 1.5)
    f.gcs_heartbeat = False
    assert f.run(10.0, lambda: f.c.mode.name == "RTL")
    assert 5.0 < f.t - f.last_hb_s < 5.1  # FS_GCS_TIMEOUT_S after the last heartbeat
    reported(f, "Failsafe: no ground station", fs.CRITICAL, mav.MAV_STATE_CRITICAL, None)
    assert f.run(30.0, lambda: not f.c.armed)
    landed_home(f)


def test_ground_station_lost_under_water_goes_on_and_returns_after_surfacing():
    f = Flight({"FS_GCS_ENABLE": 1})
    f.gcs_heartbeat = True
    dive(f)
    f.gcs_heartbeat = False  # the radio goes under
    f.run(12.0)
    assert f.c.mode.name == "GUIDED" and f.height < -0.8  # the dive goes on
    assert f.said("under water (expected)")[0] == fs.WARNING
    assert f.c.goto(4.0, 0.0, 1.5, f.ap.state).ok  # its own plan: back up, hold in the air
    assert f.run(20.0, lambda: f.height > 0.5)
    out = f.t
    assert f.run(15.0, lambda: f.c.mode.name == "RTL")
    assert f.t - out > 4.0  # the radio had FS_GCS_TIMEOUT_S to come back
    assert f.run(30.0, lambda: not f.c.armed)
    landed_home(f)


def test_ground_station_back_after_surfacing_means_no_return():
    f = Flight({"FS_GCS_ENABLE": 1})
    f.gcs_heartbeat = True
    dive(f)
    f.gcs_heartbeat = False
    f.run(8.0)
    assert f.c.goto(4.0, 0.0, 1.5, f.ap.state).ok
    assert f.run(20.0, lambda: f.height > 0.3)
    f.gcs_heartbeat = True
    f.run(10.0)
    assert f.c.mode.name == "GUIDED" and f.c.armed
    f.said("Failsafe cleared: ground station heard again")


def test_prearm_refuses_a_low_battery_and_reports_every_failed_check():
    f = Flight({"RTL_ALT_M": 12.0}, sim={"battery_soc_initial": 0.15})
    assert f.run(20.0, lambda: f.ap.state is not None and f.ap.att_est.initialised
                 and f.ap.hgt_est.ready and f.ap.state.pos_valid)
    f.run(0.5)
    r = f.c.arm(f.ap.state)
    assert not r.ok and r.reason.startswith("Arm: battery 14.") and "BATT_ARM_V" in r.reason
    n = len(f.sent)
    f.send(f.g.command_long_encode(1, 1, mav.MAV_CMD_RUN_PREARM_CHECKS, 0, 0, 0, 0, 0, 0, 0, 0))
    acks = [m for m in f.sent[n:] if m.get_type() == "COMMAND_ACK"]
    assert acks[0].result == mav.MAV_RESULT_ACCEPTED
    lines = [t for _, t in f.texts() if t.startswith("PreArm:")]
    assert any("below the reserve BATT_ARM_V 14.8 V" in t for t in lines)
    assert any("RTL_ALT_M 12 is not inside FENCE_ALT_M" in t for t in lines)
    assert not f.healthy(mav.MAV_SYS_STATUS_PREARM_CHECK)
    f.send(f.g.command_long_encode(1, 1, mav.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0,
                                   0))
    assert not f.c.armed and f.of("COMMAND_ACK")[-1].result == mav.MAV_RESULT_DENIED
    assert f.texts()[-1][1].startswith("Arm: battery 14.")  # the refusal names the check
    f.param("BATT_ARM_V", 0.0)  # the reserve off, and RTL_ALT_M back inside the fence
    f.param("RTL_ALT_M", 2.0)
    assert not f.c.prearm_failures() and f.c.arm(f.ap.state).ok


def test_a_failsafe_landing_that_misses_the_pad_settles_into_the_water():
    f = Flight(sim={"gps_glitch_s": 12.0, "gps_glitch_n_m": 25.0})
    f.takeoff(1.5)
    f.goto(5.0, 0.0, 1.5)  # over open water
    assert f.run(10.0, lambda: f.c.mode.name == "LAND")
    assert f.run(20.0, lambda: f.c.mode.name == "SURFACE")
    f.said("the pad missed, into the water")
    f.run(15.0)
    assert f.c.armed and -0.45 < f.height < -0.15 and all(f.ap.wet)  # holding at the surface


def test_disarmed_under_water_the_medium_stays_water():
    """Rotors stopped over open water (disarm --force): the vehicle sinks, and the medium it
    reports comes from its pose, not from the last frame it flew (it said air, no wet rotor,
    at 2.77 m deep)."""
    f = Flight()
    f.takeoff(1.5)
    f.goto(5.0, 0.0, 1.0)  # over open water, every rotor dry
    assert not any(f.ap.wet)
    assert f.c.disarm(f.ap.state, force=True).ok
    assert f.run(10.0, lambda: f.height < -1.5)  # fallen in, sinking: heavier than water
    assert not f.c.armed and all(f.ap.wet)
    medium = [m for m in f.of("NAMED_VALUE_INT") if m.name == "MEDIUM"][-1]
    assert medium.value == 2  # water (hauv.media.MEDIUM_NUMBER)
