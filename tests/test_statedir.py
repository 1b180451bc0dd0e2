"""--state-dir keeps the accepted mission: exactly (NaN params, the home-slot layout), written
atomically, validated again at start; a damaged file is reported and left alone."""

import math

from autopilot.loop import load_values
from autopilot.statedir import StateDir, StateError
from hauv import mission as msn


def site() -> msn.Site:
    return msn.site_from_values(load_values())


def test_a_mission_round_trips_exactly(tmp_path):
    s = site()
    lat, lon = msn.from_local(4.0, 0.0, s)
    items = (msn.MissionItem(msn.NAV_TAKEOFF, alt_m=1.2, param1=math.nan),
             msn.MissionItem(msn.NAV_WAYPOINT, lat_deg=lat, lon_deg=lon, alt_m=-1.0),
             msn.MissionItem(msn.DO_JUMP, msn.FRAME_MISSION, 1.0, 2.0),
             msn.MissionItem(msn.NAV_RETURN_TO_LAUNCH))
    sd = StateDir(tmp_path / "state")
    sd.save_mission(msn.Mission(items, home_slot=True))
    back = sd.load_mission(s)
    assert back is not None and back.home_slot and len(back) == 4
    for a, b in zip(items, back.items, strict=True):
        assert (a.command, a.frame, a.lat_deg, a.lon_deg, a.alt_m) == \
            (b.command, b.frame, b.lat_deg, b.lon_deg, b.alt_m)
        assert all((x == y) or (math.isnan(x) and math.isnan(y))
                   for x, y in zip((a.param1, a.param2, a.param3, a.param4),
                                   (b.param1, b.param2, b.param3, b.param4), strict=True))
    assert not list((tmp_path / "state").glob(".*.tmp"))  # no temporary file left behind


def test_a_damaged_mission_file_is_reported_and_kept(tmp_path):
    sd = StateDir(tmp_path / "state")
    sd.mission_file.write_text('{"items": [{"command": 16}]')  # cut short
    try:
        sd.load_mission(site())
        raise AssertionError("a damaged file must not load")
    except StateError as exc:
        assert "mission.json" in str(exc)
    assert sd.mission_file.read_text().startswith('{"items"')  # left as it was
