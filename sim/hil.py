"""The sim's MAVLink HIL codec (PX4's simulator API), apart from any socket.

Out, one datagram per frame, MAVLink 2, common dialect:
  HIL_SENSOR            every frame: IMU (m/s^2, rad/s, FRD), magnetometer (gauss), absolute
                        pressure (hPa: ISA in air, hydrostatic at the sensor under water),
                        pressure altitude (m AMSL), temperature (degC of the medium).
  HIL_GPS               at gps_rate_hz; under water fix_type 1 (NO_FIX) with zero position.
  HIL_STATE_QUATERNION  ground truth at the sim's truth rate, default 50 Hz (tests and debugging
                        only).
  DEBUG_FLOAT_ARRAY "ESC" (array_id 1) at esc_telemetry_hz, for n rotors (the vehicle's, at
                        most 16): data[0:n] rotor speed (rad/s), data[n:2n] motor current
                        (A), data[2n] bus voltage (V), data[2n+1] bus current (A), motor order
                        of the vehicle's rotor table (the naviator's: 0:8, 8:16, 16, 17).
  DEBUG_FLOAT_ARRAY "ROTOR_TRU" (array_id 2) with the truth: data[0:n] thrust (N),
                        data[n:2n] wet fraction (0 air .. 1 water), data[2n:3n] hub depth (m).
  BATTERY_STATUS        at battery_telemetry_hz: cell voltages, current, consumed, remaining.
With dvl_enabled, from component DVL_COMPONENT_ID (hauv.hil: MAV_COMP_ID_VISUAL_INERTIAL_ODOMETRY),
in the frame a bottom-locked report is ready in (sim.dvl), after HIL_SENSOR as HIL_GPS is:
  ODOMETRY              time_usec the ping's centre (when the velocity was valid); frame_id
                        MAV_FRAME_LOCAL_FRD and child_frame_id MAV_FRAME_BODY_FRD (ArduPilot's
                        AP_VisualOdom takes only these; PX4's EKF2 takes them too); x, y, z and q
                        NaN, no pose; vx, vy, vz the DVL point's velocity over the floor in body
                        FRD (the mounting rotation undone, the lever arm omega x r in it: the
                        receiver's EKF2_EV_POS-like offset is dvl_x/y/z_m); rates NaN;
                        pose_covariance[0] NaN; velocity_covariance the least-squares one in body
                        axes (m^2/s^2; its rate entries NaN); quality 1..100 from the figure of
                        merit (hauv.hil.dvl_quality, BlueOS's mapping); estimator_type
                        MAV_ESTIMATOR_TYPE_UNKNOWN (the dialect has no DVL type; PX4 takes it as
                        external vision).
  DISTANCE_SENSOR       time_boot_ms of the ping; distances in cm (min, max: the declared range;
                        current: the altitude along the sensor axis); type ULTRASOUND (acoustic);
                        orientation MAV_SENSOR_ROTATION_PITCH_270 (down: the default mount);
                        covariance cm^2; signal_quality as the quality.
With usbl_enabled, from component ACOUSTIC_COMPONENT_ID (MAV_COMP_ID_GPS2), when a fix is ready
(sim.acoustic), after those:
  GPS_INPUT             time_usec when the position was measured; gps_id 1; fix_type 3;
                        lat/lon of the transponder; horiz_accuracy the stated 1-sigma (m); hdop
                        1.0 and satellites gps_satellites (the topside GPS's, as Water Linked's
                        driver forwards them); alt, vdop, velocities and their accuracies flagged
                        ignored (the depth is the vehicle's own pressure sensor's).
In: HIL_ACTUATOR_CONTROLS: controls[0..n-1] rotor speed commands, each a fraction of its rotor
type's full scale (vehicles.RotorType.full_scale_rad_s; the naviator's 773.1 rad/s), applied
only while `mode` has MAV_MODE_FLAG_SAFETY_ARMED; the rest of the 16 are not read.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass

from pymavlink.dialects.v20 import common as mavlink

from hauv.datagram import DatagramParser
from hauv.hil import (
    ACOUSTIC_COMPONENT_ID,
    ACOUSTIC_GPS_ID,
    DVL_COMPONENT_ID,
    ESC_ARRAY_ID,
    ESC_ARRAY_NAME,
    SIM_SYSTEM_ID,
    TRUTH_ARRAY_ID,
    TRUTH_ARRAY_NAME,
    dvl_quality,
    esc_data,
    truth_data,
)
from sim.acoustic import AcousticFix
from sim.dvl import DvlReport
from sim.output import BatteryReport, FrameOutput, GroundTruth

SYSTEM_ID = SIM_SYSTEM_ID
COMPONENT_ID = mavlink.MAV_COMP_ID_USER1  # the sim is not the autopilot (compid 1)
ARMED_FLAG = mavlink.MAV_MODE_FLAG_SAFETY_ARMED
ACTUATOR_ID = mavlink.MAVLINK_MSG_ID_HIL_ACTUATOR_CONTROLS
# accel, gyro, mag (bits 0-8), abs pressure (9), pressure alt (11), temperature (12); no
# differential pressure (bit 10): there is no airspeed sensor
SENSOR_FIELDS = 0x1BFF
_INT16 = 32767
NAN = float("nan")
# what an acoustic fix does not give (Water Linked's UGPS driver flags the same, and VDOP)
FIX_IGNORED = (mavlink.GPS_INPUT_IGNORE_FLAG_ALT | mavlink.GPS_INPUT_IGNORE_FLAG_VDOP
               | mavlink.GPS_INPUT_IGNORE_FLAG_VEL_HORIZ | mavlink.GPS_INPUT_IGNORE_FLAG_VEL_VERT
               | mavlink.GPS_INPUT_IGNORE_FLAG_SPEED_ACCURACY
               | mavlink.GPS_INPUT_IGNORE_FLAG_VERTICAL_ACCURACY)


def _i16(x: float) -> int:
    return -_INT16 if x < -_INT16 else (_INT16 if x > _INT16 else int(round(x)))


@dataclass(slots=True)
class ActuatorReply:
    """A decoded HIL_ACTUATOR_CONTROLS. Read-only by convention (one a frame: not frozen, whose
    __init__ costs five times a plain one's)."""

    time_usec: int
    controls: tuple[float, ...]
    armed: bool


class HilCodec:
    """Packs a sim frame's output into one datagram; decodes replies. Counts what it rejects.

    Packing is a function of the frame alone (and the MAVLink sequence number it advances).
    stage_timer, when set, is called with ("sim encode" | "sim decode", wall seconds).
    """

    def __init__(self) -> None:
        self.mav = mavlink.MAVLink(None, srcSystem=SYSTEM_ID, srcComponent=COMPONENT_ID)
        self.mav.robust_parsing = True
        self._parser = DatagramParser(self.mav)
        self.bad_datagrams = 0
        self.bad_messages = 0
        self.invalid_controls = 0
        self.stage_timer: Callable[[str, float], None] | None = None
        self._sensor = mavlink.MAVLink_hil_sensor_message(0, *([0.0] * 13), SENSOR_FIELDS)
        self._esc = mavlink.MAVLink_debug_float_array_message(0, ESC_ARRAY_NAME, ESC_ARRAY_ID)
        self._truth = mavlink.MAVLink_debug_float_array_message(0, TRUTH_ARRAY_NAME,
                                                                  TRUTH_ARRAY_ID)
        # the underwater aids: components of their own, each with its own sequence
        self.dvl_mav = mavlink.MAVLink(None, srcSystem=SYSTEM_ID, srcComponent=DVL_COMPONENT_ID)
        self.fix_mav = mavlink.MAVLink(None, srcSystem=SYSTEM_ID,
                                       srcComponent=ACOUSTIC_COMPONENT_ID)

    def _pack(self, msg: mavlink.MAVLink_message, mav: mavlink.MAVLink | None = None) -> bytes:
        mav = self.mav if mav is None else mav
        buf = msg.pack(mav)
        mav.seq = (mav.seq + 1) & 0xFF
        return buf

    def frame(self, out: FrameOutput) -> bytes:
        """The datagram of one frame's output."""
        timer = self.stage_timer
        if timer is None:
            return self._frame(out)
        t0 = time.perf_counter()
        data = self._frame(out)
        timer("sim encode", time.perf_counter() - t0)
        return data

    def _frame(self, out: FrameOutput) -> bytes:
        usec = out.time_usec
        imu = out.imu
        m = self._sensor
        m.time_usec = usec
        m.xacc, m.yacc, m.zacc = imu.accel_frd_m_s2
        m.xgyro, m.ygyro, m.zgyro = imu.gyro_frd_rad_s
        m.xmag, m.ymag, m.zmag = imu.mag_frd_gauss
        m.abs_pressure = imu.abs_pressure_hpa
        m.pressure_alt = imu.pressure_alt_m
        m.temperature = imu.temperature_degc
        mav = self.mav  # _pack, written out
        data = m.pack(mav)
        mav.seq = (mav.seq + 1) & 0xFF
        gps, esc, battery, truth, dvl, acoustic = (out.gps, out.esc, out.battery, out.truth,
                                                   out.dvl, out.fix)
        if (gps is None and esc is None and battery is None and truth is None and dvl is None
                and acoustic is None):
            return data  # most frames: HIL_SENSOR alone
        parts = [data]
        if gps is not None:
            v = gps.vel_ned_cm_s
            fix = gps.fix_type >= 3
            speed = round(math.hypot(v[0], v[1])) if fix else 65535
            cog = round(math.degrees(math.atan2(v[1], v[0])) * 100) % 36000 if fix else 65535
            parts.append(self._pack(mavlink.MAVLink_hil_gps_message(
                usec, gps.fix_type, gps.lat_e7, gps.lon_e7, gps.alt_amsl_mm, gps.eph_cm,
                gps.epv_cm, min(speed, 65535), v[0], v[1], v[2], cog, gps.satellites)))
        if dvl is not None:
            parts.append(self._pack(_odometry(dvl), self.dvl_mav))
            parts.append(self._pack(_distance(dvl), self.dvl_mav))
        if acoustic is not None:
            parts.append(self._pack(_gps_input(acoustic), self.fix_mav))
        if esc is not None:
            e = self._esc
            e.time_usec = usec
            e.data = esc_data(esc.omega_rad_s, esc.current_a, esc.bus_voltage_v,
                              esc.bus_current_a)
            parts.append(self._pack(e))
        if battery is not None:
            parts.append(self._pack(_battery(battery)))
        if truth is not None:
            parts.append(self._pack(_state(usec, truth)))
            tr = self._truth
            tr.time_usec = usec
            tr.data = truth_data(truth.rotors.thrust_n, truth.rotors.wet, truth.rotor_depths_m)
            parts.append(self._pack(tr))
        return b"".join(parts)

    def decode(self, data: bytes) -> list[ActuatorReply]:
        """Actuator replies in one datagram. Garbage is counted, never raised."""
        timer = self.stage_timer
        if timer is None:
            return self._parse(data)
        t0 = time.perf_counter()
        replies = self._parse(data)
        timer("sim decode", time.perf_counter() - t0)
        return replies

    def _parse(self, data: bytes) -> list[ActuatorReply]:
        msgs = self._parser.messages(data)
        if msgs is None or self._parser.leftover:
            self.bad_datagrams += 1
            if msgs is None:
                return []
        out: list[ActuatorReply] = []
        for msg in msgs:
            mid = msg.get_msgId()
            if mid < 0:  # MAVLink_bad_data, or MAVLink_unknown
                self.bad_messages += 1
            elif mid == ACTUATOR_ID:
                self._take(msg, out)
        return out

    def _take(self, msg: mavlink.MAVLink_message, out: list[ActuatorReply]) -> None:
        ctl = msg.controls
        if not math.isfinite(sum(ctl)):  # float32 fields: the sum cannot overflow
            self.invalid_controls += 1
            return
        out.append(ActuatorReply(msg.time_usec, tuple(ctl), bool(msg.mode & ARMED_FLAG)))


def _odometry(r: DvlReport) -> mavlink.MAVLink_message:
    """ODOMETRY of a DVL report: body velocity only (module docstring)."""
    c = r.cov_frd_m2_s2
    cov = [c[0], c[1], c[2], NAN, NAN, NAN, c[4], c[5], NAN, NAN, NAN, c[8], NAN, NAN, NAN,
           NAN, NAN, NAN, NAN, NAN, NAN]  # upper-right triangle of the 6 x 6, row by row
    return mavlink.MAVLink_odometry_message(
        r.time_usec, mavlink.MAV_FRAME_LOCAL_FRD, mavlink.MAV_FRAME_BODY_FRD, NAN, NAN, NAN,
        [NAN] * 4, *r.vel_frd_m_s, NAN, NAN, NAN, [NAN] + [0.0] * 20, cov, 0,
        mavlink.MAV_ESTIMATOR_TYPE_UNKNOWN, dvl_quality(r.fom_m_s))


def _distance(r: DvlReport) -> mavlink.MAVLink_message:
    """DISTANCE_SENSOR of a DVL report's altitude along its axis (module docstring): PITCH_270
    for a mount looking straight down, else CUSTOM with the quaternion that turns body x (the
    field's zero rotation) onto the sensor's axis."""
    lo, hi = round(100 * r.range_min_m), round(100 * r.range_max_m)
    var_cm2 = (100.0 * r.altitude_std_m) ** 2
    ax, ay, az = r.axis_frd
    if az > 1.0 - 1e-9:
        orientation, quat = mavlink.MAV_SENSOR_ROTATION_PITCH_270, [0.0] * 4
    else:  # the shortest arc from (1, 0, 0) to the axis
        w, x, y, z = 1.0 + ax, 0.0, -az, ay
        norm = math.sqrt(w * w + x * x + y * y + z * z)
        orientation = mavlink.MAV_SENSOR_ROTATION_CUSTOM
        quat = [w / norm, x / norm, y / norm, z / norm]
    return mavlink.MAVLink_distance_sensor_message(
        r.time_usec // 1000, min(lo, 65535), min(hi, 65535),
        max(0, min(round(100 * r.altitude_m), 65535)), mavlink.MAV_DISTANCE_SENSOR_ULTRASOUND, 0,
        orientation, min(254, round(var_cm2)), quaternion=quat,
        signal_quality=dvl_quality(r.fom_m_s))


def _gps_input(f: AcousticFix) -> mavlink.MAVLink_message:
    """GPS_INPUT of an acoustic fix (module docstring)."""
    return mavlink.MAVLink_gps_input_message(
        f.time_usec, ACOUSTIC_GPS_ID, FIX_IGNORED, 0, 0, 3, f.lat_e7, f.lon_e7, 0.0, 1.0, 0.0,
        0.0, 0.0, 0.0, 0.0, f.horiz_accuracy_m, 0.0, f.satellites)


def _battery(b: BatteryReport) -> mavlink.MAVLink_message:
    cell_mv = min(65534, round(1000 * b.voltage_v / b.cells))
    first, ext = min(b.cells, 10), min(max(b.cells - 10, 0), 4)
    cells = [cell_mv] * first + [65535] * (10 - first)
    cells_ext = [cell_mv] * ext + [0] * (4 - ext)  # cells 11-14; 0 means not present
    return mavlink.MAVLink_battery_status_message(
        0, mavlink.MAV_BATTERY_FUNCTION_ALL, mavlink.MAV_BATTERY_TYPE_LIPO, _INT16, cells,
        _i16(100 * b.current_a), round(b.consumed_mah), round(b.energy_j / 100),
        max(0, min(100, round(100 * b.soc))), voltages_ext=cells_ext)  # 0 % once empty


def _state(time_usec: int, t: GroundTruth) -> mavlink.MAVLink_message:
    vn, ve, vd = t.vel_ned_m_s
    fx, fy, fz = t.specific_force_frd_m_s2
    mg = 1000.0 / 9.80665
    speed = min(round(100 * math.sqrt(vn ** 2 + ve ** 2 + vd ** 2)), 65535)
    return mavlink.MAVLink_hil_state_quaternion_message(
        time_usec, list(t.quat), *t.rate_frd_rad_s, round(t.lat_deg * 1e7),
        round(t.lon_deg * 1e7), round(1000 * t.alt_amsl_m), _i16(100 * vn), _i16(100 * ve),
        _i16(100 * vd), speed, speed, _i16(mg * fx), _i16(mg * fy), _i16(mg * fz))
