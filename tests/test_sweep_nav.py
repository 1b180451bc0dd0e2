"""The sweep's figures of navigation under water: the estimate's error growth since its last
GPS fix (est_drift_m), the time under water, the seconds an external velocity or position aid
was in use, the part of it the sim's DVL was locked; their columns after the older ones (an
older campaign's folder still resumes, blank there, and says so); the DVL and the acoustic
fix switched on and tuned by --vary; and a short flight with each."""

from __future__ import annotations

import csv
import math
from dataclasses import replace
from types import SimpleNamespace

import pytest

from sitl.sweep import cli as sweep
from sitl.sweep.campaign import RunSpec, aiding, build, draw, fly
from sitl.sweep.truthtrack import Figures, TruthTrack
from tests.test_sweep import SHORT  # a dive 2 m off the pad and back
from tests.test_sweep_out import MISSION, Stand, stand, swept  # noqa: F401 - a fixture

NAV = ("est_drift_m", "under_water_s", "aid_vel_s", "aid_pos_s", "dvl_lock_frac")
OLDER = ("run", "seed", "completed", "reason", "dive_crossing_s", "breach_crossing_s",
         "dive_tilt_deg", "breach_tilt_deg", "max_depth_m", "peak_current_a",
         "dive_reversal_m", "breach_reversal_m", "rotor_limit_ratio", "est_err_m",
         "dry_held_s", "sim_s", "wall_s")  # runs.csv's columns before these figures


class Body:
    """What estimate() reads of the sim: the time and the truth (NED position, CG depth)."""

    def __init__(self) -> None:
        self.time_s = 0.0
        self.body = SimpleNamespace(state=[0.0] * 6 + [1.0, 0.0, 0.0, 0.0] + [0.0] * 3)

    def at(self, t: float, n: float, e: float, d: float) -> Body:
        self.time_s = t
        self.body.state[:3] = [n, e, d]
        return self


def test_drift_is_the_errors_growth_since_the_last_gps_fix_under_water():
    """GPS leaves the estimate 0.3 m north of the truth; under water it then drifts 0.1 m
    east: est_err_m is the 0.32 m, est_drift_m the 0.1 m that dead reckoning added."""
    sim, t = Body(), TruthTrack()
    t.estimate(sim.at(1.0, 5.0, 0.0, -1.0), (5.3, 0.0), gps_fix_s=0.9)  # in the air
    t.estimate(sim.at(1.1, 5.0, 0.0, 0.05), (5.3, 0.0), gps_fix_s=1.0)  # the last fix
    assert t.est_drift_m == pytest.approx(0.0, abs=1e-12)
    t.estimate(sim.at(2.0, 5.5, 0.0, 0.5), (5.8, 0.1), gps_fix_s=1.0)  # dead reckoning
    t.estimate(sim.at(3.0, 6.0, 0.0, 0.5), (6.3, 0.05), gps_fix_s=1.0)
    f = t.figures()
    assert f.est_drift_m == pytest.approx(0.1) and f.est_err_m == pytest.approx(math.hypot(0.3,
                                                                                          0.1))
    # in the air the error may grow (it is GPS's): neither figure counts it
    t.estimate(sim.at(4.0, 6.0, 0.0, -0.5), (7.0, 0.0), gps_fix_s=1.0)
    assert t.figures().est_drift_m == pytest.approx(0.1)


def test_a_fix_while_the_cg_is_already_under_moves_the_reference():
    """The antenna sits above the CG: GPS goes on for a moment after the CG is under; the
    growth counts from the last fix the estimate took, not from the CG's going under."""
    sim, t = Body(), TruthTrack()
    t.estimate(sim.at(1.0, 0.0, 0.0, 0.02), (0.0, 0.2), gps_fix_s=1.0)
    t.estimate(sim.at(1.1, 0.0, 0.0, 0.05), (0.0, 0.5), gps_fix_s=1.1)  # GPS moved it
    t.estimate(sim.at(1.2, 0.0, 0.0, 0.08), (0.0, 0.55), gps_fix_s=1.1)
    f = t.figures()
    assert f.est_drift_m == pytest.approx(0.05) and f.est_err_m == pytest.approx(0.55)


def test_without_a_gps_fix_there_is_no_growth_to_measure():
    sim, t = Body(), TruthTrack()
    t.estimate(sim.at(1.0, 0.0, 0.0, 0.5), (0.4, 0.0))
    f = t.figures()
    assert f.est_err_m == pytest.approx(0.4) and f.est_drift_m is None
    assert f.aid_vel_s == 0.0 and f.aid_pos_s == 0.0


def test_aid_seconds_count_only_under_water():
    sim, t = Body(), TruthTrack()
    assert t.figures().aid_vel_s is None  # never fed: not a run's estimate
    for k in range(1, 401):  # 1 s at 400 Hz: the first quarter in the air
        d = -0.1 if k <= 100 else 0.3
        t.estimate(sim.at(k / 400, 0.0, 0.0, d), (0.0, 0.0), 0.0, aid_vel=True,
                   aid_pos=k > 300)
    f = t.figures()
    assert f.aid_vel_s == pytest.approx(0.75) and f.aid_pos_s == pytest.approx(0.25)


class Sim:
    """What step() reads of a simulator, the DVL's last ping included (None: no DVL)."""

    def __init__(self, dvl: bool) -> None:
        from sim.model import load_config
        self.model = load_config().model
        self.time_s = 0.0
        self.body = SimpleNamespace(state=[0.0] * 6 + [1.0, 0.0, 0.0, 0.0] + [0.0] * 3)
        self.motors = SimpleNamespace(current_a=[0.0] * 8)
        self.dvl = SimpleNamespace(last_ping=None) if dvl else None

    def rotors(self):
        wet = 1.0 if self.body.state[2] > 0.5 else 0.0
        return SimpleNamespace(omega_rad_s=(0.0,) * 8, wet=(wet,) * 8)


def test_time_under_water_and_the_dvl_locked_part_of_it():
    for with_dvl in (True, False):
        s, t = Sim(with_dvl), TruthTrack()
        for k in range(1, 801):  # 2 s: the first in the air, then under, locked half of it
            s.time_s = k / 400
            s.body.state[2] = -1.0 if k <= 400 else 1.0
            if with_dvl:
                s.dvl.last_ping = SimpleNamespace(locked=k > 600)
            t.step(s)
        f = t.figures()
        assert f.under_water_s == pytest.approx(1.0)
        assert f.dvl_lock_frac == (pytest.approx(0.5) if with_dvl else None)


def test_an_aid_is_in_use_as_long_as_the_estimator_keeps_its_source():
    """A velocity aid for 2 x EV_MAX_AGE_S after it was fused, a position one for 2 x
    EV_POS_MAX_AGE_S (as autopilot.estimation.extnav drops a source)."""
    from autopilot.estimation.extnav import ExtNav, ExtNavParams
    ext = ExtNav(ExtNavParams(max_age_s=0.2, pos_max_age_s=1.0))
    ap = SimpleNamespace(extnav=ext, last_time_s=None)
    assert aiding(ap) == (False, False)
    ap.last_time_s = 10.0
    assert aiding(ap) == (False, False)
    ext.last_vel_s, ext.last_pos_s = 9.7, 8.5
    assert aiding(ap) == (True, True)
    ap.last_time_s = 10.45
    assert aiding(ap) == (False, True)
    ap.last_time_s = 10.6
    assert aiding(ap) == (False, False)


def test_the_nav_columns_come_after_the_older_ones_and_read_back(tmp_path):
    from sitl.sweep import out as so
    assert (*OLDER, *NAV) == so.COLUMNS  # the older ones where they were
    c = so.Campaign("m.yaml", 2, 0, (), 300.0, "hauv-sitl sweep m.yaml")
    f = Figures(0.4, 0.5, 1.0, 2.0, 1.4, 4.5, (), 0.0, 0.0, 0.9, 0.8, 0.2, 0.125, 41.25,
                40.0, 0.0, 0.975)
    rows = [so.RunRow(0, 7, True, "", f, 60.0, 1.5, ()),
            so.RunRow(1, 8, True, "", replace(f, aid_vel_s=30.0, dvl_lock_frac=0.5), 60.0, 1.5,
                      ())]
    so.write_csv(tmp_path / "runs.csv", rows, ())
    so.write_json(tmp_path / "summary.json", so.summary(rows, c, 3.0, "1 worker", False))
    back, _ = so.read_rows(tmp_path, c)
    assert back == rows
    doc = so.summary(rows, c, 3.0, "1 worker", False)
    assert doc["figures"]["aid_vel_s"]["p50"] == 35.0
    lines = {ln.split()[0]: ln.split() for ln in so.text(doc).splitlines()[2:]}
    assert lines["est_drift_m"][-1] == "0.125"  # the most: the worst growth
    assert lines["aid_vel_s"][1:] == ["(low)", "2", "35.000", "30.100", "30.000"]  # the least
    assert lines["dvl_lock_frac"][-1] == "0.500"


def test_an_older_campaigns_folder_resumes_with_its_rows_blank_in_the_new_columns(
        tmp_path, stand, capsys):  # noqa: F811 - the fixture
    """A folder an older sweep wrote (runs.csv without the columns) goes on: its rows are
    kept, blank where they have no figure, the runs left flown, and the sweep says so."""
    out = tmp_path / "c"
    args = ["--runs", "3", "--seed", "1", "--out", str(out)]
    assert swept(capsys, *args)[0] == 0
    with (out / "runs.csv").open(newline="") as f:
        table = list(csv.DictReader(f))
    with (out / "runs.csv").open("w", newline="") as f:  # as the older sweep wrote it
        w = csv.DictWriter(f, OLDER, extrasaction="ignore")
        w.writeheader()
        w.writerows(table[:2])
    Stand.made = []
    rc, err, _ = swept(capsys, *args, "--resume")
    assert rc == 0 and [e.asked for e in stand.made] == [[2]]
    assert ("the 2 rows kept were written before the columns est_drift_m, under_water_s, "
            "aid_vel_s, aid_pos_s, dvl_lock_frac: those are blank for them") in err
    with (out / "runs.csv").open(newline="") as f:
        again = list(csv.DictReader(f))
    assert [r["run"] for r in again] == ["0", "1", "2"]
    assert all(again[k][n] == "" for k in (0, 1) for n in NAV)
    assert all(again[k][n] == table[k][n] for k in (0, 1) for n in OLDER if n != "wall_s")


def test_the_dvl_and_the_acoustic_fix_are_switched_on_and_tuned_by_vary():
    vary = sweep.parse_vary(["dvl_enabled=1:1", "usbl_enabled=1:1", "dvl_noise_m_s=0.02:0.02",
                             "usbl_noise_min_m=0.5:0.5", "dvl_pitch_deg=30:30"])
    assert [(v.name, v.file, v.is_int) for v in vary[:2]] == [("dvl_enabled", "vehicle", True),
                                                              ("usbl_enabled", "vehicle", True)]
    spec = RunSpec(SHORT, "short.yaml", 0, 0, vary)
    sim, ap, _ = build(spec, draw(spec))
    assert sim.dvl is not None and sim.usbl is not None
    assert sim.dvl.p.noise_m_s == 0.02 and sim.dvl.p.mount_rpy_deg[1] == 30.0
    assert sim.usbl.p.noise_min_m == 0.5
    off, _, _ = build(RunSpec(SHORT, "short.yaml", 0, 0), draw(RunSpec(SHORT, "s", 0, 0)))
    assert off.dvl is None and off.usbl is None
    with pytest.raises(sweep.UsageError, match="whole number"):
        sweep.parse_vary(["dvl_enabled=0:0.5"])
    with pytest.raises(sweep.UsageError, match=r"bounds \[0, 1\]"):
        sweep.parse_vary(["usbl_enabled=1:2"])


HOLD = """mission:
  - takeoff: {alt: 0.8}
  - waypoint: {north: 2, east: 0, alt: 0.8}
  - waypoint: {north: 2, east: 0, alt: -0.5}
  - loiter: {seconds: 5}
  - waypoint: {north: 2, east: 0, alt: 0.8}
  - rtl: {}
"""  # a dive 2 m off the pad, 5 s held 0.5 m deep, home to land


def fly_hold(*vary: str):
    return fly(RunSpec(HOLD, "hold.yaml", 3, 0, sweep.parse_vary(list(vary))))


@pytest.mark.sitl  # three flights, in process
def test_a_flight_with_the_dvl_is_velocity_aided_under_water_and_one_without_is_not():
    """A level dive held 0.5 m deep, about 8 s under water: without aids nothing is in use and
    dead reckoning adds centimetres to the error GPS left (est_drift_m against est_err_m);
    with the DVL it is locked from its first ping in the water and its velocity in use from
    a second after GPS is lost (aids wait while GPS velocity is fresh); with the acoustic fix,
    its positions (which move the estimate off GPS's error: est_drift_m is no drift then)."""
    plain = fly_hold()
    dvl = fly_hold("dvl_enabled=1:1")
    fix = fly_hold("usbl_enabled=1:1")
    for row in (plain, dvl, fix):
        assert row.completed, row.reason
        assert 6.0 < row.figures.under_water_s < 15.0, row.figures
    p, d, u = plain.figures, dvl.figures, fix.figures
    assert p.aid_vel_s == 0.0 and p.aid_pos_s == 0.0 and p.dvl_lock_frac is None
    assert p.est_drift_m < 0.15 and p.est_drift_m < p.est_err_m / 2, p
    assert d.dvl_lock_frac > 0.95 and d.aid_pos_s == 0.0 and d.est_drift_m < 0.15, d
    assert d.under_water_s - 2.0 < d.aid_vel_s < d.under_water_s, d
    assert u.aid_vel_s == 0.0 and u.dvl_lock_frac is None, u
    assert u.under_water_s - 2.0 < u.aid_pos_s < u.under_water_s, u


def test_the_naviators_dvl_mount_keeps_lock_level_and_in_the_cruise():
    """Its declared mount, over the pool's flat floor at the mission's depth: four beams
    from 12 deg nose up to 72 deg nose down (the cruise is at CRUISE_PITCH_DEG nose down);
    looking straight down it has two in the cruise, no lock."""
    from params import load
    from sim.dvl import Dvl, DvlParams
    from sim.dynamics import initial_state
    from sim.floor import Floor
    from sim.model import load_config
    values = load_config().values
    cruise = load("autopilot")["CRUISE_PITCH_DEG"].value

    def good(pitch_deg: float, mount: dict | None = None) -> int:
        d = Dvl(DvlParams.from_values({**values, **(mount or {})}), Floor.flat(3.0), 0)
        s = initial_state((5.0, 5.0, 1.35), pitch_rad=math.radians(pitch_deg))
        return sum(d.ping(0.0, s)[0].good)
    assert values["dvl_pitch_deg"] == 30.0
    for pitch in (12.0, 9.6, 0.0, -35.0, -cruise, -72.0):
        assert good(pitch) == 4, pitch
    assert good(13.0) < 3 and good(-73.0) < 3  # the mount's window, no wider
    assert good(-cruise, {"dvl_pitch_deg": 0.0}) == 2
