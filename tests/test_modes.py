"""The mode registry: one identity per mode, numbers clients already decode."""

import pytest

from hauv.modes import AIR, BY_NAME, MODES, WATER, mode


def test_names_and_numbers_are_unique_and_short():
    assert len({m.name for m in MODES}) == len(MODES)
    assert len({m.number for m in MODES}) == len(MODES)
    assert all(len(m.name) <= 16 and m.name.isupper() for m in MODES)
    assert all(m.media <= {AIR, WATER} and m.media for m in MODES)


def test_air_modes_use_arducopter_numbers_and_water_modes_stay_clear_of_them():
    copter = {"STABILIZE": 0, "ALT_HOLD": 2, "AUTO": 3, "GUIDED": 4, "RTL": 6, "LAND": 9,
              "POSHOLD": 16}
    for name, number in copter.items():
        assert BY_NAME[name].number == number
    assert all(m.number > 28 for m in MODES if m.name not in copter)


def test_lookup_by_name_or_number():
    assert mode("cruise").number == 31
    assert mode(16).name == "POSHOLD"
    with pytest.raises(KeyError, match="CRUISE"):
        mode("FLY_AWAY")


def test_a_behaviour_needs_only_its_context_and_asks_for_the_next_mode():
    """BREACH made on a stand-in for the commander: at altitude it hands over to POSHOLD in
    its result, holding that height; the context is read, never written."""
    from types import SimpleNamespace

    from autopilot.loop import load_values
    from autopilot.modes.behaviours import BEHAVIOURS, Behaviour
    from autopilot.modes.context import Handover
    from autopilot.modes.leg import LegParams
    from autopilot.modes.nav import PilotInput, VehicleState
    from hauv import mission as m

    v = load_values()
    ctx = SimpleNamespace(v=v, site=m.site_from_values(v),
                          leg_params=lambda: LegParams.from_values(v), guided_target=None,
                          speed_max_m_s=None, fs_mode=None, dive_depth_m=1.0,
                          breach_alt_m=1.5, sticks=PilotInput, say=lambda *_: None,
                          mission_runner=lambda: None)
    before = dict(vars(ctx))

    def st(t: float, h: float) -> VehicleState:
        return VehicleState(t, (5.0, 5.0), (0.0, 0.0), h, 0.0, 0.0, 0.0, True, 5.0)
    b: Behaviour = BEHAVIOURS["BREACH"](ctx, st(0.0, -1.0))
    assert not isinstance(b.update(st(0.0, -1.0)), Handover)  # rising
    out = b.update(st(1.0, 1.5))
    assert isinstance(out, Handover) and (out.mode, out.hold_height_m) == ("POSHOLD", 1.5)
    assert out.reason == "BREACH: at altitude" and out.nav.height_m == 1.5
    assert vars(ctx) == before


def test_under_water_a_leg_arrives_still_and_cruise_stops_by_its_coast():
    import math

    from autopilot.loop import load_values
    from autopilot.modes.leg import CRUISE, WATER, Leg, LegParams
    from autopilot.modes.nav import VehicleState
    v = load_values()
    p = LegParams.from_values(v)
    leg = Leg(lambda: p, 8.0, 0.0, -1.0)

    def st(n: float, vn: float, pitch: float = 0.0, climb: float = 0.0) -> VehicleState:
        return VehicleState(0.0, (n, 0.0), (vn, 0.0), -1.0, climb, 0.0, pitch, True)
    leg.update(st(3.0, 0.0))
    assert leg.update(st(3.0, 0.0)).cruise_pitch_rad is not None and leg.phase == CRUISE
    # at 0.28 m/s it coasts about 0.98 m while rotating upright (70 deg at 10 deg/s): it turns
    # upright that far out, not at CRUISE_STOP_M (0.4 m)
    coast = 0.5 * 0.28 * p.cruise_pitch_rad / p.cruise_rot_rad_s
    assert coast > v["CRUISE_STOP_M"]
    leg.update(st(8.0 - coast - 0.05, 0.28, pitch=-1.2))
    assert leg.phase == CRUISE
    leg.update(st(8.0 - coast + 0.05, 0.28, pitch=-1.2))
    assert leg.phase == WATER
    # within the radius, upright, but still coasting: not there; still: there
    leg.update(st(7.9, 0.15))
    assert not leg.arrived
    leg.update(st(7.9, 0.05, climb=0.15))
    assert not leg.arrived
    leg.update(st(7.9, 0.05, climb=0.02))
    assert leg.arrived
    leg.update(st(7.9, 0.0, pitch=math.radians(20.0)))
    assert not leg.arrived
