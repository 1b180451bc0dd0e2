"""The autopilot's multi-rate schedule (autopilot.schedule), from the frames it says each slow
group ran in (Autopilot.trace), never from a clock: over a whole mission flown in process no
frame runs two slow groups, every group runs on odd frames only and at its declared rate; a
set of rates that cannot be scheduled so is refused and the old value kept; the scheduler
itself on many rate sets; and the rate loop and the allocation still run every frame."""

from __future__ import annotations

import itertools
import math
import re

import pytest
from hypothesis import given, settings
from hypothesis import strategies as hs
from pymavlink.dialects.v20 import development as mav

import missions
from autopilot import paramtable
from autopilot import schedule as sch
from autopilot.loop import Autopilot
from sitl.sweep import campaign
from tests.helpers.flight import Flight

DEFAULT = paramtable.load().values
RATES = {n: DEFAULT[n] for n in sch.NAMES}


def rates(**hz: float) -> dict[str, float]:
    return {**RATES, **hz}


def frames_of(s: sch.Schedule, cycles: int = 3) -> dict[int, list[str]]:
    """frame -> the slow groups the schedule runs in it, over a few cycles (frames from 1)."""
    out: dict[int, list[str]] = {}
    for f in range(1, cycles * len(s.slots) + 1):
        out[f] = [g.name for g in s.groups if g.runs(f)]
        assert s.at(f)[0] == (out[f][0] if out[f] else None)
    return out


def assert_sound(s: sch.Schedule) -> None:
    """One slow group a frame at most, on odd frames only, each at its rate."""
    for f, ran in frames_of(s).items():
        assert len(ran) <= 1, (f, ran)
        assert not ran or f % 2 == 1, (f, ran)
    for g in s.groups:
        assert g.period_frames * g.rate_hz == pytest.approx(s.loop_hz)
        assert g.offset_frames % 2 == 1


def test_the_default_rates_run_the_estimator_then_the_commander_then_the_outer_loops():
    s = sch.make(DEFAULT)
    got = {g.name: (g.period_frames, g.offset_frames) for g in s.groups}
    assert got == {sch.ESTIMATOR: (4, 1), sch.COMMANDER: (8, 3), sch.POSITION: (8, 7)}
    assert (s.att_period_frames, s.att_offset_frames) == (2, 1)  # odd frames: after the outer
    assert [slot for slot, _ in s.slots] == [None, sch.ESTIMATOR, None, sch.COMMANDER, None,
                                             sch.ESTIMATOR, None, sch.POSITION]
    assert_sound(s)


@pytest.mark.parametrize(("hz", "why"), [
    ({"POS_LOOP_HZ": 60.0}, "not a whole number of 400 Hz frames"),
    ({"POS_LOOP_HZ": 400.0}, "every frame, even ones too"),
    ({"CMD_LOOP_HZ": 80.0}, "every 5 frames, even ones too"),
    ({"POS_LOOP_HZ": 100.0}, "no way to give each its own odd frames .they would take "
                             "125% of the odd frames"),
    ({"EST_HOR_HZ": 200.0}, "no way to give each its own odd frames"),
    ({"CMD_LOOP_HZ": 100.0, "POS_LOOP_HZ": 25.0},
     "no way to give each its own odd frames"),  # 225 Hz
    ({"EST_HOR_HZ": 50.0, "CMD_LOOP_HZ": 400 / 6, "POS_LOOP_HZ": 50.0},
     "EST_HOR_HZ every 8 frames and CMD_LOOP_HZ every 6 always meet"),
    ({"ATT_LOOP_HZ": 300.0}, "ATT_LOOP_HZ 300 Hz is not a whole number"),
    ({"ATT_LOOP_HZ": 800.0}, "faster than the 400 Hz frames"),
    ({"LOOP_RATE_HZ": 250}, "EST_HOR_HZ 100 Hz is not a whole number of 250 Hz frames"),
])
def test_rates_that_cannot_be_scheduled_say_why(hz, why):
    with pytest.raises(sch.ScheduleError, match=why):
        sch.make(rates(**hz))
    assert re.search(why, sch.check(rates(**hz)) or "")


@pytest.mark.parametrize("hz", [
    {"ATT_LOOP_HZ": 400.0}, {"ATT_LOOP_HZ": 100.0}, {"POS_LOOP_HZ": 25.0},
    {"EST_HOR_HZ": 50.0, "CMD_LOOP_HZ": 100.0},
    {"LOOP_RATE_HZ": 800, "EST_HOR_HZ": 200.0, "CMD_LOOP_HZ": 100.0, "POS_LOOP_HZ": 100.0},
    {"LOOP_RATE_HZ": 200, "EST_HOR_HZ": 50.0, "CMD_LOOP_HZ": 25.0, "POS_LOOP_HZ": 25.0,
     "ATT_LOOP_HZ": 200.0},
    {"EST_HOR_HZ": 400 / 12, "CMD_LOOP_HZ": 400 / 12, "POS_LOOP_HZ": 400 / 12},
])
def test_other_rates_that_fit_are_scheduled(hz):
    s = sch.make(rates(**hz))
    assert_sound(s)
    att = [f for f in range(1, 3 * len(s.slots)) if s.at(f)[1]]
    assert all(b - a == s.att_period_frames for a, b in itertools.pairwise(att))
    pos = s.group(sch.POSITION)
    if pos.period_frames % s.att_period_frames == 0:  # the attitude loop follows the outer
        assert all(s.at(f)[1] for f in range(1, 3 * len(s.slots)) if pos.runs(f))


def exists(periods: list[int]) -> bool:
    """By brute force: odd offsets, no two groups meeting in a frame over a whole cycle."""
    cycle = math.lcm(*periods)
    for offs in itertools.product(*(range(1, p, 2) for p in periods)):
        taken = [set(range(o, cycle, p)) for p, o in zip(periods, offs)]
        if sum(map(len, taken)) == len(set().union(*taken)):
            return True
    return False


@settings(max_examples=80, deadline=None)
@given(hs.lists(hs.sampled_from([2, 4, 6, 8, 12, 16, 24]), min_size=3, max_size=3))
def test_the_scheduler_finds_offsets_exactly_when_there_are_some(periods):
    hz = {p: 400.0 / k for p, k in zip(("EST_HOR_HZ", "CMD_LOOP_HZ", "POS_LOOP_HZ"), periods)}
    why = sch.check(rates(**hz))
    assert (why is None) == exists(periods), why
    if why is None:
        assert_sound(sch.make(rates(**hz)))


# a whole mission, from the trace


@pytest.mark.sitl
def test_over_a_whole_mission_each_slow_group_runs_alone_on_odd_frames_at_its_rate(
        monkeypatch):
    built: list[Autopilot] = []
    ran: dict[int, list[str]] = {}
    real_build = campaign.build

    def build(spec, d):
        sim, ap, flight = real_build(spec, d)
        ap.trace = lambda frame, group: ran.setdefault(frame, []).append(group)
        built.append(ap)
        return sim, ap, flight
    monkeypatch.setattr(campaign, "build", build)
    row = campaign.fly(campaign.RunSpec(missions.path("naviator").read_text(), "naviator", 0,
                                        0))
    assert row.completed, row.reason
    (ap,) = built
    frames = ap.frame
    assert frames > 20_000 and ran and max(ran) <= frames  # a minute of 400 Hz frames
    # one slow group a frame, the links' (their telemetry, on even frames) counted too
    assert all(len(groups) == 1 for groups in ran.values()), \
        [(f, g) for f, g in ran.items() if len(g) > 1][:5]
    s = ap.schedule
    ours = {f: n for f, (n,) in ran.items() if n in {g.name for g in s.groups}}
    assert all(f % 2 == 1 for f in ours), [f for f in ours if f % 2 == 0][:5]
    runs = {g.name: [f for f, n in sorted(ours.items()) if n == g.name] for g in s.groups}
    for name in (sch.ESTIMATOR, sch.COMMANDER):  # armed or not, from the first frame on
        g = s.group(name)
        assert all(g.runs(f) for f in runs[name])
        assert abs(len(runs[name]) - frames / g.period_frames) <= 1, (name, len(runs[name]))
    g = s.group(sch.POSITION)  # the outer loops run while the vehicle flies: one stretch
    flown = runs[sch.POSITION]
    assert flown and all(b - a == g.period_frames for a, b in itertools.pairwise(flown))
    flying_s = (flown[-1] - flown[0]) / s.loop_hz
    assert 40.0 < flying_s < 80.0 and len(flown) == round(flying_s * g.rate_hz) + 1


# a set the schedule cannot keep


def test_a_rate_that_collides_is_refused_and_the_old_one_kept():
    f = Flight()
    f.link.params._send = f.link._send  # the echo too, to what the ground station got
    ap, table = f.ap, f.link.table
    before = ap.schedule
    f.send(f.g.param_set_encode(1, 1, b"POS_LOOP_HZ", 100.0, mav.MAV_PARAM_TYPE_REAL32))
    assert ap.v["POS_LOOP_HZ"] == 50.0 and table.value("POS_LOOP_HZ") == 50.0
    assert ap.schedule is before
    echo = [m for m in f.of("PARAM_VALUE") if m.param_id == "POS_LOOP_HZ"]
    assert echo and echo[-1].param_value == 50.0  # the ground station sees the value kept
    severity, text = f.said("Param refused")
    assert severity == mav.MAV_SEVERITY_WARNING
    assert "no way to give each its own odd frames" in text
    assert "POS_LOOP_HZ stays 50 (50 or 25 would fit)" in text
    assert [m for m in f.of("PARAM_ERROR") if m.param_id == "POS_LOOP_HZ"]  # refused, not taken
    for name, bad in (("POS_LOOP_HZ", 60.0), ("ATT_LOOP_HZ", 300.0), ("CMD_LOOP_HZ", 400.0)):
        old, version = ap.v[name], table.version
        ok, why = table.set(name, bad)
        assert not ok and f"{name} stays {old:g}" in why, (name, why)
        assert ap.v[name] == old and ap.schedule is before and table.version == version, name
    assert table.set("POS_LOOP_HZ", 25.0)[0] and ap.v["POS_LOOP_HZ"] == 25.0  # one that fits
    assert ap.schedule.group(sch.POSITION).period_frames == 16
    assert not table.set("POS_LOOP_HZ", 100.0)[0] and ap.v["POS_LOOP_HZ"] == 25.0
    assert table.set("POS_LOOP_HZ", 50.0)[0] and ap.schedule == before


def test_a_refusal_names_the_nearest_rates_that_fit():
    assert sch.suggest(rates(POS_LOOP_HZ=60.0), "POS_LOOP_HZ") == [50.0, 25.0]
    assert sch.suggest(rates(ATT_LOOP_HZ=300.0), "ATT_LOOP_HZ") == [400.0, 200.0]
    assert sch.suggest(rates(EST_HOR_HZ=200.0), "EST_HOR_HZ") == [100.0, 50.0]
    for fit in sch.suggest(rates(CMD_LOOP_HZ=80.0), "CMD_LOOP_HZ", most=5):
        assert sch.check(rates(CMD_LOOP_HZ=fit)) is None


def test_rates_that_cannot_be_scheduled_stop_a_start():
    with pytest.raises(sch.ScheduleError, match="POS_LOOP_HZ 60"):
        Autopilot(paramtable.load({"POS_LOOP_HZ": 60.0}))


# the fast loops


@pytest.mark.sitl
def test_the_rate_loop_and_the_allocation_run_every_frame_on_that_frames_gyro():
    f = Flight()
    f.takeoff(1.2)
    ap = f.ap
    torques: list[tuple[int, tuple[float, ...], tuple[float, ...]]] = []
    allocated: list[int] = []
    real_torque, real_allocate = ap.att_ctl.rate_torque, ap.allocator.allocate

    def rate_torque(dt, rate_frd, sp, hold=(False, False, False)):
        torques.append((ap.frame, rate_frd, tuple(ap.att_est.bias)))
        return real_torque(dt, rate_frd, sp, hold)

    def allocate(*args):
        allocated.append(ap.frame)
        return real_allocate(*args)
    ap.att_ctl.rate_torque, ap.allocator.allocate = rate_torque, allocate
    first = ap.frame + 1
    outs, gyros = [], []
    for _ in range(3 * 8):  # three cycles of the schedule: every phase, thrice
        gyros.append(f.sim.output.imu.gyro_frd_rad_s)
        f.step()
        outs.append(ap.last_output)
    frames = list(range(first, ap.frame + 1))
    assert [fr for fr, _, _ in torques] == frames and allocated == frames
    assert [o.frame for o in outs] == frames
    for (_, rate, bias), gyro in zip(torques, gyros, strict=True):  # the frame's gyro, less
        assert rate == tuple(g - b for g, b in zip(gyro, bias))  # the bias then
    assert len({g for g in gyros}) == len(gyros)  # the noisy gyro changes every frame ...
    assert all(a.commands != b.commands for a, b in itertools.pairwise(outs))  # ... so do they


@pytest.mark.sitl
def test_an_arming_between_frames_waits_for_the_commanders_demand():
    """A disarm and an arming between two frames (a ground station's, in flight): the loops
    do not fly the demand the commander made before them; the rotors stay stopped until its
    next run says what to do (here: nothing, GUIDED without a target on arming)."""
    f = Flight()
    f.takeoff(1.2)
    c, ap = f.c, f.ap
    assert any(ap.last_output.commands)
    assert c.disarm(ap.state, force=True).ok and c.arm(ap.state).ok
    cmd = ap.schedule.group(sch.COMMANDER)
    while True:
        f.step()
        assert not any(ap.last_output.commands), ap.frame
        if cmd.runs(ap.frame):
            break
    for _ in range(2 * cmd.period_frames):  # and it says: stay on the ground
        f.step()
        assert not any(ap.last_output.commands), ap.frame
