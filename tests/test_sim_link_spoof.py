"""The sim link against a second sender and forged frames while flying (found by an independent
red-team run through the public sim port): the simulator core and a SimLink stepped together in
process, lockstep, the link's replies decoded as the sim does. Each attack is a few datagrams;
the vehicle must fly on, armed, where it was."""

from __future__ import annotations

import math
import time

import pytest
from pymavlink.dialects.v20 import common as mav

from autopilot.link.sim_link import SimLink
from autopilot.loop import Autopilot, load_values
from sim.hil import HilCodec
from sim.model import load_config
from sim.simulator import Simulator
from tests.helpers.flight import SimTruth
from tests.helpers.transport import Recorder

pytestmark = [pytest.mark.sitl,  # one worker flies the module's SITL for all its tests
              pytest.mark.xdist_group("test_sim_link_spoof")]

SIM = ("127.0.0.1", 4560)
ROGUE = ("127.0.0.1", 4999)


class LinkFlight(SimTruth):
    def __init__(self, seed: int = 4) -> None:
        self.ap = Autopilot(load_values())
        self.link = SimLink(self.ap, ("127.0.0.1", 0))
        self.link.sock.close()
        self.sink = Recorder()
        self.link.sock = self.sink  # type: ignore[assignment]
        self.sim = Simulator(load_config(), seed=seed, truth_rate_hz=0)
        self.sim.step([0.0] * len(self.sim.model.rotors), False)  # no frame is stamped 0
        self.codec = HilCodec()
        self.g = mav.MAVLink(None, 1, 51)

    def step(self) -> None:
        """One lockstep frame: the sim's datagram in, the reply for that frame applied."""
        self.sink.sent.clear()
        self.link.handle(self.codec.frame(self.sim.output), SIM)
        replies = [r for data, to in self.sink.sent if to == SIM
                   for r in self.codec.decode(data) if r.time_usec == self.sim.time_usec]
        assert replies, "no answer to the simulator's frame"
        self.sim.step(replies[-1].controls, replies[-1].armed)

    def run(self, seconds: float) -> list[float]:
        """Fly; the true heights (m)."""
        out = []
        for _ in range(round(seconds * 400)):
            self.step()
            out.append(self.height)
        return out

    def takeoff(self, height_m: float = 1.5) -> None:
        self.run(1.5)
        c, st = self.ap.commander, self.ap.state
        assert c.arm(st).ok and c.takeoff(height_m, st).ok
        self.run(8.0)
        assert abs(self.height - height_m) < 0.1

    def sensor(self, t_s: float, acc=(0.0, 0.0, -9.81)) -> bytes:
        return mav.MAVLink_hil_sensor_message(round(t_s * 1e6), *acc, 0, 0, 0, 0.2, 0, 0.4,
                                              1013.0, 0, 20, 20, 0x1FFF).pack(self.g)

    def gps(self, t_s: float, vn_cm_s: int = 0) -> bytes:
        v = self.ap.v
        return mav.MAVLink_hil_gps_message(
            round(t_s * 1e6), 3, round(v["home_lat_deg"] * 1e7), round(v["home_lon_deg"] * 1e7),
            20000, 50, 80, abs(vn_cm_s), vn_cm_s, 0, 0, 0, 10).pack(self.g)

    def answered(self, to: tuple) -> int:
        return sum(1 for _, a in self.sink.sent if a == to)


@pytest.fixture(scope="module")
def flight():
    f = LinkFlight()
    f.takeoff()
    return f


def flies_on(f: LinkFlight, seconds: float = 2.0, tol_m: float = 0.15) -> None:
    """Holding 1.5 m, armed in GUIDED, over the pad (GPS wanders 0.3 m, 1-sigma)."""
    heights = f.run(seconds)
    assert f.ap.commander.armed and f.ap.commander.mode.name == "GUIDED"
    assert max(abs(h - 1.5) for h in heights) < tol_m, (min(heights), max(heights))
    assert math.hypot(*f.pos) < 1.2, f.pos


def test_a_second_sender_is_not_heard_while_the_simulator_is(flight):
    f, before = flight, flight.link.stats.foreign
    for _ in range(400):  # a second sim 0.25 s ahead, reporting a 3 m/s^2 climb, 1:1
        f.link.handle(f.sensor(f.sim.time_s + 0.25, (0.0, 0.0, -12.81)), ROGUE)
        f.link.handle(f.gps(f.sim.time_s + 0.25, 500), ROGUE)
        f.step()
    assert f.link.stats.foreign - before == 800 and f.answered(ROGUE) == 0
    flies_on(f)


def test_a_clock_leap_in_flight_is_refused_however_many_frames_follow(flight):
    f = flight
    t_last, bad = f.ap.last_time_s, f.link.stats.bad_datagrams
    hour = f.sim.time_s + 3600.0
    f.sink.sent.clear()
    for k in range(5):  # from the simulator's own address, going on from each other
        f.link.handle(f.sensor(hour + 0.0025 * k), SIM)
    assert f.link.stats.bad_datagrams - bad == 5 and f.ap.last_time_s == t_last
    assert not f.sink.sent  # none answered
    for k in range(5):  # and an hour back
        f.link.handle(f.sensor(max(0.0, f.sim.time_s - 3600.0) + 0.0025 * k), SIM)
    assert f.link.stats.bad_datagrams - bad == 10 and f.ap.commander.armed
    flies_on(f)


def test_gps_off_the_clock_or_with_an_absurd_velocity_is_refused(flight):
    f, hor = flight, flight.ap.hor_est
    dropped = f.ap.gps_dropped
    before = (list(hor.pos_ne_m), list(hor.vel_ne_m_s))
    f.link.handle(f.gps(f.sim.time_s + 3600.0), SIM)  # home, at rest, but stamped an hour on
    assert f.ap.gps_dropped == dropped + 1
    assert (hor.pos_ne_m, hor.vel_ne_m_s) == before[0:2]
    flies_on(f)
    before = list(hor.vel_ne_m_s)
    f.link.handle(f.gps(f.sim.time_s + 0.001, 32767), SIM)  # 327 m/s north, on the clock
    assert hor.vel_ne_m_s == before and hor.refused_since is not None
    flies_on(f)
    assert hor.refused_since is None  # the simulator's next fixes were taken


def test_a_sensor_value_beyond_any_full_scale_is_not_flown(flight):
    f = flight
    bad, h = f.link.stats.bad_datagrams, f.ap.hgt_est.height_m
    f.sink.sent.clear()
    f.link.handle(f.sensor(f.sim.time_s + 0.001, (0.0, 0.0, -3e38)), SIM)
    assert f.link.stats.bad_datagrams == bad + 1 and not f.sink.sent
    assert f.ap.hgt_est.height_m == h
    flies_on(f)


def test_the_stop_after_a_lost_answer_is_stale_to_a_lockstep_sim(flight):
    f = flight
    f.step()
    prev_us = f.sim.time_usec - 2500
    f.link.handle(f.codec.frame(f.sim.output), SIM)  # answered, but say the answer was lost
    f.sink.sent.clear()
    f.link.watch(time.monotonic() + 0.5)  # no frame for FS_SIM_TIMEOUT_S
    stops = [r for data, to in f.sink.sent if to == SIM for r in f.codec.decode(data)]
    assert stops and all(not r.armed and not any(r.controls) for r in stops)
    # not the frame the sim waits on (it would step on it), but the one before: stale
    assert {r.time_usec for r in stops} == {prev_us}
