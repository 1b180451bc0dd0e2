"""The parameter declarations and override files (params/)."""

import pytest

import params
from sim.model import load_config


def test_every_declaration_has_unit_bounds_source_and_reason():
    for name in ("vehicle", "world"):
        for d in params.load(name).values():
            assert d.unit and d.doc and d.source in ("Table I", "assumption"), d.name
            assert d.min <= d.value <= d.max, d.name
    names = list(params.load("vehicle")) + list(params.load("world"))
    assert len(names) == len(set(names))  # declared once across both files


def test_override_file_forms(tmp_path):
    f = tmp_path / "o.yaml"
    f.write_text("water_depth_m: 5\nsite:\n  home_lat_deg: {value: 10.5}\nk_q_m5: 3e-7\n")
    cfg = load_config(world_file=f)
    assert cfg.values["water_depth_m"] == 5.0
    assert cfg.values["home_lat_deg"] == 10.5
    assert cfg.values["k_q_m5"] == 3e-7  # YAML reads 3e-7 as a string: still a number
    assert cfg.model.floor_depth_m == 5.0


@pytest.mark.parametrize("text, needle", [
    ("water_depth_m: -4\n", "water_depth_m"),
    ("no_such_param: 1\n", "no_such_param"),
    ("site: {home_lat_deg: {unit: deg}}\n", "home_lat_deg"),
    ("mass_kg: heavy\n", "mass_kg"),
    ("battery_cells: 3.5\n", "battery_cells"),
    ("- 1\n- 2\n", "mapping"),
    ("mass_kg: [1\n", "YAML"),
])
def test_bad_override_files_name_the_problem(tmp_path, text, needle):
    f = tmp_path / "bad.yaml"
    f.write_text(text)
    with pytest.raises(params.ParamError, match=needle):
        load_config(vehicle_file=f)


def test_missing_file_is_a_param_error(tmp_path):
    with pytest.raises(params.ParamError, match="cannot read"):
        load_config(world_file=tmp_path / "nope.yaml")


def test_autopilot_names_fit_mavlink_param_id():
    """PARAM_VALUE's param_id holds 16 characters: a longer name could not be set over MAVLink."""
    decls = params.load("autopilot")
    too_long = [n for n in decls if len(n) > 16]
    assert not too_long
    assert not set(decls) & (set(params.load("vehicle")) | set(params.load("world")))
