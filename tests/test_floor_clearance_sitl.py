"""A sloped floor (a world file) and a mission leg that would meet it, flown by `hauv-sitl`
(both processes, lockstep, the mission uploaded over MAVLink): the vehicle keeps its clearance
(the truth log's clearance_m) or refuses the leg.

The world: the floor 3 m deep at 4 m north of the pad, rising 12 deg to the north, so 1.30 m
deep at 12 m north; the sim's DVL on, looking straight down. The mission dives at 6.5 m north
(2.47 m of water) to 1.5 m and runs north at that depth to 12 m: the feet (0.23 m under the CG)
meet the slope near 10 m north. Legs are flown upright (CRUISE_MIN_M 20: in CRUISE's 70 deg the
DVL sees no floor).

- The autopilot has the world's chart (hauv-sitl --world): the upload is refused, the item
  named.
- Its chart is flat (its --params sets floor_slope_deg 0: a slope no chart shows): it flies
  the leg, held FLOOR_CLEAR_M (0.5 m) over the floor the DVL sees, says so, reaches the point
  above its depth and goes on; the truth log's clearance never falls under 0.5 m less
  TOLERANCE_M. The same flight with FLOOR_CLEAR_M 0 meets the floor (the test can fail).
"""

from pathlib import Path

import pytest
from pymavlink.dialects.v20 import development as mav

from hauv import mission as msn
from sim.truthlog import read
from sitl.harness import last_row
from tests.helpers.sitlproc import Sitl
from tests.helpers.udpgcs import Gcs, upload

pytestmark = [pytest.mark.sitl]

CLEAR_M = 0.5
# the truth under the clearance the DVL gives: its altitude (a level sensor's: the mean of
# four slant ranges) reads about 0.06 m long tilted 20 deg over a 12 deg slope, and the
# foot uphill stands a few centimetres nearer the floor than the one under the DVL
TOLERANCE_M = 0.15
WORLD = ("water_depth_m: 3.0\nfloor_slope_deg: 12.0\nfloor_downhill_deg: 180.0\n"
         "floor_ref_n_m: 4.0\ndvl_enabled: 1\ndvl_pitch_deg: 0.0\n")
HOME = (40.5215, -74.4613)  # params/world.yaml's
# where the dive goes down: held 0.5 m over the floor, the leg is flown at about 0.1 m/s
# (FLOOR_TILT_DEG), so it starts where the floor is near enough to matter soon after it
DIVE_N_M = 6.5


def _wp(n: float, e: float, alt: float, cmd: int = msn.NAV_WAYPOINT,
        p1: float = 0.0) -> msn.MissionItem:
    lat, lon = msn.from_local(n, e, msn.Site(*HOME, 20.0))
    return msn.MissionItem(cmd, param1=p1, lat_deg=lat, lon_deg=lon, alt_m=alt)


MISSION = [
    msn.MissionItem(msn.NAV_TAKEOFF, alt_m=1.0),
    _wp(DIVE_N_M, 0.0, 1.0),
    _wp(DIVE_N_M, 0.0, -1.5),  # the dive, over 2.47 m of water
    _wp(12.0, 0.0, -1.5),  # level, north up the slope: it rises to 1.30 m under the point
    _wp(12.0, 0.0, -1.5, msn.NAV_LOITER_TIME, 3.0),
]
LEG = 3  # the leg that meets the floor


def _texts(gcs: Gcs) -> list[str]:
    """Every STATUSTEXT, a chunked one joined (its chunks share an id)."""
    out: list[str] = []
    open_id = 0
    for m in gcs.all["STATUSTEXT"]:
        if m.id and m.id == open_id and m.chunk_seq > 0:
            out[-1] += m.text
        else:
            out.append(m.text)
        open_id = m.id
    return out


def _sitl(tmp: Path, **params: float) -> Sitl:
    world = tmp / "slope.yaml"
    world.write_text(WORLD)
    extra = ["--world", str(world)]
    if params:
        p = tmp / "params.yaml"
        p.write_text("".join(f"{k}: {v}\n" for k, v in params.items()))
        extra += ["--params", str(p)]
    return Sitl(tmp / "logs", *extra, speedup=0)


def _fly(tmp: Path, clear_m: float) -> tuple[dict, Gcs]:
    """The mission on the uncharted slope with FLOOR_CLEAR_M clear_m: the truth log and the
    ground station (its STATUSTEXTs and MISSION_ITEM_REACHEDs), once the loiter after the leg
    is done, or (without floor keeping) the truth log has the vehicle on the floor under water,
    or 150 s of sim time have passed since the dive (the leg stuck on the floor)."""
    sitl = _sitl(tmp, FLOOR_CLEAR_M=clear_m, CRUISE_MIN_M=20.0, floor_slope_deg=0.0)
    try:
        gcs = Gcs(sitl.ports.gcs, keep=("MISSION_ITEM_REACHED", "STATUSTEXT"))
        gcs.wait(lambda: "HEARTBEAT" in gcs.last and "ATTITUDE" in gcs.last, 30, "telemetry")
        assert upload(gcs, MISSION) == mav.MAV_MISSION_ACCEPTED, gcs.texts[-3:]
        gcs.wait_armable(60)
        gcs.command(mav.MAV_CMD_MISSION_START)
        reached = gcs.all["MISSION_ITEM_REACHED"]
        gcs.wait(lambda: any(m.seq == 2 for m in reached), 300, "the dive")
        dived = gcs.t()

        def on_the_floor() -> bool:
            truth = next(sitl.log_dir.glob("*-truth.csv"), None)
            row = None if clear_m > 0.0 or truth is None else last_row(truth)
            return row is not None and row["up_m"] < -0.3 and row["clearance_m"] <= 0.02

        gcs.wait(lambda: any(m.seq == len(MISSION) - 1 for m in reached) or on_the_floor()
                 or gcs.t() > dived + 150.0, 600, "the leg and the loiter, or 150 s")
    finally:
        sitl.close()
    return read(next(sitl.log_dir.glob("*-truth.csv"))), gcs


def test_a_charted_slope_refuses_the_leg_that_would_meet_it(tmp_path):
    sitl = _sitl(tmp_path)
    try:
        gcs = Gcs(sitl.ports.gcs, keep=("STATUSTEXT",))
        gcs.wait(lambda: "HEARTBEAT" in gcs.last, 30, "a heartbeat")
        assert upload(gcs, MISSION) == mav.MAV_MISSION_INVALID_PARAM7
        gcs.wait(lambda: any("1.30 m deep" in t for t in _texts(gcs)), 5, "the refusal")
        text = next(t for t in _texts(gcs) if "Mission refused" in t)
        assert f"item {LEG}: NAV_WAYPOINT: depth 1.50 m is below the charted floor there: " \
               "1.30 m deep" in text, text
    finally:
        sitl.close()


def _lowest_under_water(log: dict) -> tuple[float, float]:
    """The lowest clearance (m) and the farthest north (m) with the CG under water."""
    under = [i for i, up in enumerate(log["up_m"]) if up < -0.3]
    return min(log["clearance_m"][i] for i in under), max(log["n_m"][i] for i in under)


def test_an_uncharted_slope_is_kept_off_by_the_dvl_range(tmp_path):
    log, gcs = _fly(tmp_path, CLEAR_M)
    low, north = _lowest_under_water(log)
    print(f"FLOOR_CLEAR_M {CLEAR_M}: lowest clearance {low:.3f} m, north {north:.2f} m")
    assert low >= CLEAR_M - TOLERANCE_M, low
    assert north > 11.0  # it flew the leg up the slope, to its point
    texts = _texts(gcs)
    print("\n".join(texts))
    said = [x for x in texts if x.startswith(f"Floor: mission item {LEG}'s depth 1.50 m "
                                             "stopped at")]
    assert said and "FLOOR_CLEAR_M 0.5 m over the floor the DVL sees" in said[0], texts
    assert any(x.startswith(f"Mission: item {LEG} reached") and "above its depth" in x
               for x in texts), texts
    assert any(m.seq == len(MISSION) - 1 for m in gcs.all["MISSION_ITEM_REACHED"])  # on


def test_without_floor_keeping_the_same_leg_meets_the_floor(tmp_path):
    log, gcs = _fly(tmp_path, 0.0)
    low, north = _lowest_under_water(log)
    print(f"FLOOR_CLEAR_M 0: lowest clearance {low:.3f} m, north {north:.2f} m")
    assert low <= 0.02, low  # on the floor: this is what the limit keeps it from
    assert not any(x.startswith("Floor:") for x in _texts(gcs))
