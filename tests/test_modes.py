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
