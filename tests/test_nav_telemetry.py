"""What the estimate uses, on the wire: ESTIMATOR_STATUS's flags, NAMED_VALUE_INT NAVSRC, the
autopilot's DISTANCE_SENSOR (the height above the floor) and LOCAL_POSITION_NED /
GLOBAL_POSITION_INT sent only while the position is valid, from an Autopilot at rest on
synthetic sensor frames (on the pad with GPS, under water without, under water with a
companion's DVL-like odometry, floor range and acoustic fix) and its ground-station link in
process: real pymavlink bytes in, message objects out, sim time."""

from __future__ import annotations

import math

import pytest
from pymavlink.dialects.v20 import development as mav

from autopilot import paramtable
from autopilot.link import extnav, telemetry
from autopilot.link.gcs_link import GcsLink
from autopilot.loop import Autopilot
from autopilot.messages import GpsFix, ImuFrame
from hauv import navsource as ns
from hauv.frames import EARTH_RADIUS_M

DT = 1.0 / 400
NAN = math.nan
SURFACE_HPA = 1013.0
DEPTH_M = 1.0
FLOOR_M = 1.64  # the companion's range to the floor
GCS = ("127.0.0.1", 9)
E = mav  # the flags by their MAVLink names
GPS_FLAGS = (E.ESTIMATOR_ATTITUDE | E.ESTIMATOR_VELOCITY_HORIZ | E.ESTIMATOR_VELOCITY_VERT
             | E.ESTIMATOR_POS_HORIZ_REL | E.ESTIMATOR_POS_HORIZ_ABS | E.ESTIMATOR_POS_VERT_ABS
             | E.ESTIMATOR_PRED_POS_HORIZ_REL | E.ESTIMATOR_PRED_POS_HORIZ_ABS)


class NoSocket:
    """The link's transport: nothing goes anywhere (what it sends is kept as messages)."""

    def sendto(self, data: bytes, addr) -> int:
        return len(data)

    def getsockname(self) -> tuple[str, int]:
        return GCS

    def close(self) -> None:
        pass


class Bench:
    """An autopilot at rest, level, on the sim clock, with its ground-station link: GPS at
    10 Hz while `gps` (on the pad), the pressure of `depth_m` under the surface, and a
    companion (system 1, component 197) whose messages go in as bytes."""

    def __init__(self, **overrides) -> None:
        self.ap = Autopilot(paramtable.load(overrides))
        self.link = GcsLink(self.ap, [], sock=NoSocket())
        self.sent: list = []
        self.link._send = lambda msg, to=None: self.sent.append(msg)
        self.t = 0.0
        self.gps = True
        self.depth_m = -0.23  # the CG on the pad: 0.23 m above the surface
        self.companion = mav.MAVLink(None, srcSystem=1, srcComponent=197)
        self.gcs = mav.MAVLink(None, srcSystem=255, srcComponent=190)
        self.dec = mav.MAVLink(None)
        self.lat, self.lon = self.ap.hor_est.home
        self.run(2.0)  # levelled, calibrated, GPS in

    def pressure_hpa(self) -> float:
        """At the sensor, with the CG depth_m under the surface (the boot's surface pressure:
        the pad's reading taken as 0.23 m up)."""
        v, p_s = self.ap.v, self.ap.hgt_est.p_surface_hpa
        if p_s is None:
            return SURFACE_HPA
        d = self.depth_m + v["baro_z_m"]
        rho = v["rho_water_kg_m3"] if d > 0.0 else v["rho_air_kg_m3"]
        return p_s + rho * v["g_air_m_s2"] * d / 100.0

    def run(self, seconds: float, each=None) -> None:
        """Tick for seconds, the link's streams after each; each(t) before every tick."""
        for _ in range(round(seconds / DT)):
            self.t += DT
            k = round(self.t / DT)
            if self.gps and k % 40 == 0:
                self.ap.gps(GpsFix(self.t, True, (0.0, 0.0, 0.0), self.lat, self.lon))
            if each is not None:
                each(self.t, k)
            out = self.ap.tick(ImuFrame(self.t, (0.0, 0.0, -9.81), (0.0, 0.0, 0.0),
                                        (0.2, 0.0, 0.4), self.pressure_hpa()))
            self.link.after_tick(out)

    def dive(self) -> None:
        """Down to DEPTH_M over 2 s, GPS gone at the surface, and 2 s more to settle."""
        self.gps = False
        start = self.depth_m

        def down(t: float, _k: int, t0=self.t) -> None:
            self.depth_m = start + (DEPTH_M - start) * min(1.0, (t - t0) / 2.0)
        self.run(4.0, down)
        assert self.ap.state.height_m == pytest.approx(-DEPTH_M, abs=0.05)

    # the companion
    def send(self, msg) -> None:
        (m,) = [x for x in [self.dec.parse_char(bytes([b])) for b in msg.pack(
            self.companion)] if x]
        extnav.on_message(self.ap, m)

    def dvl(self, t: float, k: int) -> None:
        """A still vehicle's body velocity at 20 Hz and the range to the floor at 10 Hz."""
        if k % 20 == 0:
            vc = [0.03 ** 2 if i in (0, 6, 11) else NAN for i in range(21)]
            self.send(mav.MAVLink_odometry_message(
                round(t * 1e6), mav.MAV_FRAME_LOCAL_FRD, mav.MAV_FRAME_BODY_FRD, NAN, NAN, NAN,
                [NAN] * 4, 0.0, 0.0, 0.0, NAN, NAN, NAN, [NAN] * 21, vc, 0,
                mav.MAV_ESTIMATOR_TYPE_VIO, 80))
        if k % 40 == 0:
            self.send(mav.MAVLink_distance_sensor_message(
                round(t * 1e3), 5, 5000, round(FLOOR_M * 100), mav.MAV_DISTANCE_SENSOR_ULTRASOUND,
                0, mav.MAV_SENSOR_ROTATION_PITCH_270, 4))

    def acoustic(self, t: float, k: int) -> None:
        """An acoustic fix at home, 0.3 s late, at 2 Hz (position only)."""
        if k % 200 == 0:
            flags = (mav.GPS_INPUT_IGNORE_FLAG_VEL_HORIZ | mav.GPS_INPUT_IGNORE_FLAG_VEL_VERT
                     | mav.GPS_INPUT_IGNORE_FLAG_ALT)
            self.send(mav.MAVLink_gps_input_message(
                round((t - 0.3) * 1e6), 1, flags, 0, 0, 3, round(self.lat * 1e7),
                round(self.lon * 1e7), 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.3, 0.0, 12))

    # what the ground station sees
    def now(self, kind: str) -> list:
        """The messages of `kind` the streams would send now (REQUEST_MESSAGE's answer)."""
        mid = getattr(mav, f"MAVLINK_MSG_ID_{kind}")
        mid = telemetry.ALIASES.get(mid, mid)
        return [m for m in self.link.streams.build(mid, self.ap) if m.get_type() == kind]

    def status(self):
        """(ESTIMATOR_STATUS, NAVSRC's value) now."""
        es, nv = self.link.streams.build(mav.MAVLINK_MSG_ID_ESTIMATOR_STATUS, self.ap)
        assert nv.get_type() == "NAMED_VALUE_INT" and nv.name == ns.NAME
        return es, nv.value

    def of(self, kind: str, name: str | None = None) -> list:
        return [m for m in self.sent if m.get_type() == kind
                and (name is None or m.name == name)]

    def request(self, msg_id: int) -> int:
        """REQUEST_MESSAGE through the link: the ack's result."""
        self.sent.clear()
        self.link.handle(self.gcs.command_long_encode(1, 1, mav.MAV_CMD_REQUEST_MESSAGE, 0,
                                                      msg_id, 0, 0, 0, 0, 0, 0).pack(self.gcs),
                         GCS)
        (ack,) = self.of("COMMAND_ACK")
        return ack.result


def flags_named(flags: int) -> set[str]:
    return {mav.enums["ESTIMATOR_STATUS_FLAGS"][1 << i].name for i in range(12)
            if flags & 1 << i}


def test_in_air_with_gps_every_flag_of_a_gps_fix_and_the_position_sent():
    b = Bench()
    es, bits = b.status()
    assert flags_named(es.flags) == flags_named(GPS_FLAGS), flags_named(es.flags)
    assert bits == ns.GPS and ns.words(bits) == "gps"
    assert (es.vel_ratio, es.pos_horiz_ratio, es.pos_horiz_accuracy) == (0.0, 0.0, 0.0)
    assert es.time_usec == round(b.t * 1e6)
    assert b.now("LOCAL_POSITION_NED") and b.now("GLOBAL_POSITION_INT")
    assert b.now("DISTANCE_SENSOR") == []
    # the streams: ESTIMATOR_STATUS and NAVSRC at 1 Hz, no DISTANCE_SENSOR without a floor
    b.sent.clear()
    b.run(5.0)
    assert len(b.of("ESTIMATOR_STATUS")) == len(b.of("NAMED_VALUE_INT", ns.NAME)) == 5
    assert b.of("DISTANCE_SENSOR") == [] and len(b.of("LOCAL_POSITION_NED")) == 25
    assert {m.value for m in b.of("NAMED_VALUE_INT", ns.NAME)} == {ns.GPS}


def test_an_aid_while_gps_is_fresh_is_on_standby_and_a_gps_glitch_is_flagged():
    b = Bench()
    b.run(0.5, b.dvl)
    es, bits = b.status()
    assert bits == ns.GPS | ns.STANDBY and ns.words(bits) == "gps (aid on standby)"
    assert es.flags & E.ESTIMATOR_POS_VERT_AGL  # the floor range is kept, even so
    assert not es.flags & E.ESTIMATOR_GPS_GLITCH
    b.run(1.0)  # the aid gone: standby lapses with its source
    assert b.status()[1] == ns.GPS
    lat_far = b.lat + math.degrees(20.0 / EARTH_RADIUS_M)  # 20 m north: past the 3 m gate

    def glitch(t: float, k: int) -> None:
        if k % 40 == 20:
            b.ap.gps(GpsFix(t, True, (0.0, 0.0, 0.0), lat_far, b.lon))
    b.gps = False
    b.run(1.0, glitch)
    assert b.status()[0].flags & E.ESTIMATOR_GPS_GLITCH


def test_under_water_dead_reckoning_then_past_its_limit_no_position_is_sent():
    b = Bench(DR_MAX_S=6.0)
    b.dive()  # 4 s without GPS
    es, bits = b.status()
    assert bits == ns.DEAD_RECKONING and ns.words(bits) == "dead reckoning"
    assert es.flags & E.ESTIMATOR_POS_HORIZ_REL and es.flags & E.ESTIMATOR_POS_HORIZ_ABS
    assert not es.flags & (E.ESTIMATOR_VELOCITY_HORIZ | E.ESTIMATOR_PRED_POS_HORIZ_REL
                           | E.ESTIMATOR_PRED_POS_HORIZ_ABS | E.ESTIMATOR_POS_VERT_AGL)
    assert es.flags & E.ESTIMATOR_POS_VERT_ABS and es.flags & E.ESTIMATOR_ATTITUDE
    (lp,) = b.now("LOCAL_POSITION_NED")
    assert lp.z == pytest.approx(DEPTH_M, abs=0.05)
    assert b.now("GLOBAL_POSITION_INT")[0].relative_alt < -900
    b.run(2.5)  # past DR_MAX_S since the last fix: no valid position
    es, bits = b.status()
    assert bits == 0 and ns.words(bits) == "none"
    assert not es.flags & (E.ESTIMATOR_POS_HORIZ_REL | E.ESTIMATOR_POS_HORIZ_ABS)
    assert b.now("LOCAL_POSITION_NED") == b.now("GLOBAL_POSITION_INT") == []
    b.sent.clear()
    b.run(1.0)
    assert b.of("LOCAL_POSITION_NED") == b.of("GLOBAL_POSITION_INT") == []
    assert b.of("VFR_HUD")[-1].alt == pytest.approx(-DEPTH_M, abs=0.05)  # the depth still goes
    assert not b.of("SYS_STATUS")[-1].onboard_control_sensors_health \
        & mav.MAV_SYS_STATUS_SENSOR_GPS
    assert b.request(mav.MAVLINK_MSG_ID_GLOBAL_POSITION_INT) \
        == mav.MAV_RESULT_TEMPORARILY_REJECTED and not b.of("GLOBAL_POSITION_INT")
    assert b.request(mav.MAVLINK_MSG_ID_ESTIMATOR_STATUS) == mav.MAV_RESULT_ACCEPTED
    assert b.of("ESTIMATOR_STATUS") and b.of("NAMED_VALUE_INT", ns.NAME)[0].value == 0


def test_under_water_aided_by_a_dvl_and_an_acoustic_fix():
    b = Bench(DR_MAX_S=6.0)
    b.dive()
    b.run(1.0, b.dvl)
    es, bits = b.status()
    assert bits == ns.VELOCITY_AID and ns.words(bits) == "dvl"
    assert es.flags & E.ESTIMATOR_VELOCITY_HORIZ and es.flags & E.ESTIMATOR_POS_VERT_AGL
    assert es.flags & E.ESTIMATOR_PRED_POS_HORIZ_REL
    assert not es.flags & E.ESTIMATOR_PRED_POS_HORIZ_ABS
    (ds,) = b.now("DISTANCE_SENSOR")  # the autopilot's, pointing down, as ArduSub relays it
    assert ds.orientation == mav.MAV_SENSOR_ROTATION_PITCH_270
    assert ds.current_distance == round(FLOOR_M * 100) and ds.min_distance <= \
        ds.current_distance <= ds.max_distance and ds.covariance == 255
    b.sent.clear()
    b.run(2.0, b.dvl)  # the floor at the position stream's rate while it is fresh
    assert len(b.of("DISTANCE_SENSOR")) == 10  # 5 Hz, as GLOBAL_POSITION_INT's default
    assert b.request(mav.MAVLINK_MSG_ID_DISTANCE_SENSOR) == mav.MAV_RESULT_ACCEPTED
    # a velocity aid alone is dead reckoning as the estimate counts it: past DR_MAX_S since
    # the last position fix the position is not valid, and not sent, though the DVL is in use
    assert b.status()[1] == ns.VELOCITY_AID and not b.now("LOCAL_POSITION_NED")

    def both(t: float, k: int) -> None:
        b.dvl(t, k)
        b.acoustic(t, k)
    b.run(3.0, both)
    es, bits = b.status()
    assert bits == ns.VELOCITY_AID | ns.POSITION_AID and ns.words(bits) == "dvl+acoustic"
    assert es.flags & E.ESTIMATOR_PRED_POS_HORIZ_ABS and es.flags & E.ESTIMATOR_POS_HORIZ_ABS
    (lp,) = b.now("LOCAL_POSITION_NED")  # a position fix: valid again, sent again
    assert math.hypot(lp.x, lp.y) < 0.3 and lp.z == pytest.approx(DEPTH_M, abs=0.05)
    b.run(3.0, b.acoustic)  # the DVL stops: within twice EV_MAX_AGE_S, and the floor with it
    es, bits = b.status()
    assert bits == ns.POSITION_AID and ns.words(bits) == "acoustic"
    assert not es.flags & E.ESTIMATOR_POS_VERT_AGL and b.now("DISTANCE_SENSOR") == []
    assert b.request(mav.MAVLINK_MSG_ID_DISTANCE_SENSOR) == mav.MAV_RESULT_TEMPORARILY_REJECTED
    b.run(2.2)  # the acoustic fix stops: dead reckoning from it
    assert b.status()[1] == ns.DEAD_RECKONING and b.now("LOCAL_POSITION_NED")


def test_the_source_in_use_shows_in_navsrc_as_it_changes_and_its_stream_is_settable():
    b = Bench(DR_MAX_S=60.0)
    b.dive()
    b.sent.clear()
    b.run(1.0)  # dead reckoning: a 1 Hz status of it before the aid, whatever the phase
    b.run(2.0, b.dvl)
    b.run(2.0)

    def seen() -> list[int]:
        vals = [m.value for m in b.of("NAMED_VALUE_INT", ns.NAME)]
        return [x for i, x in enumerate(vals) if i == 0 or vals[i - 1] != x]
    assert seen() == [ns.DEAD_RECKONING, ns.VELOCITY_AID, ns.DEAD_RECKONING], seen()
    b.link.handle(b.gcs.command_long_encode(1, 1, mav.MAV_CMD_SET_MESSAGE_INTERVAL, 0,
                                            mav.MAVLINK_MSG_ID_ESTIMATOR_STATUS, 2e5, 0, 0, 0,
                                            0, 0).pack(b.gcs), GCS)
    assert b.of("COMMAND_ACK")[-1].result == mav.MAV_RESULT_ACCEPTED
    b.sent.clear()
    b.run(2.0)
    assert len(b.of("ESTIMATOR_STATUS")) == len(b.of("NAMED_VALUE_INT", ns.NAME)) == 10
    b.link.handle(b.gcs.command_long_encode(1, 1, mav.MAV_CMD_SET_MESSAGE_INTERVAL, 0,
                                            mav.MAVLINK_MSG_ID_ESTIMATOR_STATUS, -1, 0, 0, 0,
                                            0, 0).pack(b.gcs), GCS)
    b.run(0.01)  # a stream's new interval starts with one at once, off too
    b.sent.clear()
    b.run(2.0)
    assert b.of("ESTIMATOR_STATUS") == [] and b.of("NAMED_VALUE_INT", ns.NAME) == []
    assert b.of("NAMED_VALUE_INT", "MEDIUM")  # the other NAMED_VALUE_INTs go on


def test_the_new_streams_are_in_the_stream_table_at_their_rates():
    assert telemetry.STREAMS[mav.MAVLINK_MSG_ID_ESTIMATOR_STATUS][0] == 1.0
    assert telemetry.STREAMS[mav.MAVLINK_MSG_ID_DISTANCE_SENSOR][0] == \
        telemetry.STREAMS[mav.MAVLINK_MSG_ID_GLOBAL_POSITION_INT][0]


@pytest.mark.parametrize(("bits", "words"), [
    (None, "?"), (0, "none"), (ns.GPS, "gps"), (ns.VELOCITY_AID, "dvl"),
    (ns.POSITION_AID, "acoustic"), (ns.VELOCITY_AID | ns.POSITION_AID, "dvl+acoustic"),
    (ns.DEAD_RECKONING, "dead reckoning"), (ns.GPS | ns.STANDBY, "gps (aid on standby)")])
def test_navsrc_in_words(bits, words):
    assert ns.words(bits) == words
