"""Vehicle files: the shipped ones resolve (the naviator to the declared X8 exactly), a file
over a base changes only what it says, and every kind of bad file is refused with one line
naming the file, the line and the reason."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

import params
import vehicles
from vehicles.authority import authority, missing_axes

NAVIATOR_ROWS = [(45.0, "upper", "ccw"), (-45.0, "upper", "cw"), (-135.0, "upper", "ccw"),
                 (135.0, "upper", "cw"), (-45.0, "lower", "ccw"), (45.0, "lower", "cw"),
                 (135.0, "lower", "ccw"), (-135.0, "lower", "cw")]


def test_the_naviator_is_the_declared_x8_exactly():
    v = vehicles.load()
    assert v.name == "naviator" and v.n_rotors == 8
    val = {n: d.value for n, d in params.load("vehicle").items()}
    assert v.values == val  # the declarations as they are
    d, gap, arm_z = val["arm_length_m"], val["column_gap_m"], val["arm_z_m"]
    for r, (deg, layer, spin) in zip(v.rotors, NAVIATOR_ROWS, strict=True):
        a = math.radians(deg)
        z = arm_z - gap / 2 if layer == "upper" else arm_z + gap / 2
        assert r.pos_frd_m == (d * math.cos(a), d * math.sin(a), z)  # bit for bit
        assert r.spin_z == (-1.0 if spin == "ccw" else 1.0) and r.layer == layer
        assert r.axis_frd == (0.0, 0.0, -1.0) and r.type.name == "main"
        assert r.type.k_t_m4 == val["k_t_m4"] and r.type.omega_max_water_rad_s == 23.25
    assert [r.number for r in v.rotors] == list(range(1, 9))


def test_every_shipped_vehicle_loads_and_can_hover_in_air_and_in_water():
    assert {"naviator", "flatquad", "hydrone"} <= set(vehicles.names())
    for name in vehicles.names():
        v = vehicles.load(name)
        assert missing_axes(v.rotors) == (4, []), name
        for medium in ("air", "water"):
            a = authority(v, medium)
            assert 0.0 < a.hover_fraction < 0.6, (name, a)
            assert min(a.roll_nm, a.pitch_nm, a.yaw_nm) > 0.0, (name, a)


def test_a_file_over_a_base_changes_only_what_it_says(tmp_path):
    f = tmp_path / "heavy.yaml"
    f.write_text("base: naviator\nmass_kg: {value: 2.4, source: scales, doc: weighed}\n"
                 "rotor_types:\n  big: {k_t_m4: 2.0e-5}\n"
                 "autopilot:\n  CUT_BAND_M: 0.1\n")
    v = vehicles.load(f)
    assert v.values["mass_kg"] == 2.4 and v.decls["mass_kg"].source == "scales"
    assert v.n_rotors == 8 and v.rotors == vehicles.load().rotors  # the base's table
    assert v.rotor_types["big"].k_t_m4 == 2.0e-5
    assert v.rotor_types["big"].k_q_m5 == v.values["k_q_m5"]  # the rest from main
    assert v.autopilot == {"CUT_BAND_M": 0.1}
    assert v.files == (str(vehicles.path("naviator")), str(f))
    g = tmp_path / "six.yaml"
    g.write_text("base: heavy.yaml\nrotors:\n" + "".join(
        f"  - {{arm_deg: {a}, layer: {layer}, spin: {s}, type: big}}\n"
        for a in (30, 90, 150, 210, 270, 330)
        for layer, s in (("upper", "ccw" if a % 60 == 30 else "cw"),
                         ("lower", "cw" if a % 60 == 30 else "ccw"))))
    six = vehicles.load(g)
    assert six.n_rotors == 12 and six.values["mass_kg"] == 2.4
    assert all(r.type.name == "big" for r in six.rotors)


ROW = "  - {x_m: 0.2, y_m: 0.2, z_m: 0.0, spin: ccw}\n"
QUAD = ("rotors:\n  - {x_m: 0.2, y_m: 0.2, z_m: 0.0, spin: ccw}\n"
        "  - {x_m: -0.2, y_m: -0.2, z_m: 0.0, spin: ccw}\n"
        "  - {x_m: 0.2, y_m: -0.2, z_m: 0.0, spin: cw}\n"
        "  - {x_m: -0.2, y_m: 0.2, z_m: 0.0, spin: cw}\n")

BAD = {  # name: (file text, what the one line must say, the line it names)
    "not YAML": ("base: naviator\nrotors: [\n", "not valid YAML", 3),
    "not a mapping": ("- 1\n- 2\n", "expected a mapping", None),
    "unknown field": ("base: naviator\nrotor_tpyes: {}\n", "did you mean rotor_types", 2),
    "unknown declaration": ("base: naviator\nmass_kgs: 2.0\n", "did you mean mass_kg", 2),
    "out of bounds": ("base: naviator\nmass_kg: 500\n", "outside [0.1, 50.0]", 2),
    "wrong unit": ("base: naviator\nmass_kg: {value: 2, unit: lb}\n", "declared in 'kg'", 2),
    "no rotors": ("base: naviator\nrotors: []\n", "expected a list of rotor rows", 2),
    "17 rotors": ("base: naviator\nrotors:\n" + "".join(
        f"  - {{x_m: {0.1 * k}, y_m: 0.0, z_m: 0.0, spin: cw}}\n" for k in range(17)),
        "at most 16 rotors", 2),
    "no such type": ("base: naviator\n" + QUAD.replace("spin: cw}\n", "spin: cw, type: "
                                                        "jet}\n", 1), "no rotor type 'jet'", 5),
    "bad spin": ("base: naviator\n" + QUAD.replace("spin: ccw", "spin: left", 1),
                 "spin 'left': cw or ccw", 3),
    "missing z": ("base: naviator\nrotors:\n  - {x_m: 0.2, y_m: 0.2, spin: ccw}\n",
                  "its hub: x_m, y_m and z_m", 3),
    "both forms": ("base: naviator\nrotors:\n  - {x_m: 0.2, y_m: 0.2, z_m: 0, arm_deg: 45, "
                   "spin: ccw}\n", "not both", 3),
    "same hub twice": ("base: naviator\nrotors:\n" + ROW + ROW, "its hub is rotor 1's", 4),
    "one spin only": ("base: naviator\n" + QUAD.replace("spin: cw", "spin: ccw"),
                      "yaw", 2),
    "a line of rotors": ("base: naviator\nrotors:\n" + "".join(
        f"  - {{x_m: {x}, y_m: 0.0, z_m: 0.0, spin: {s}}}\n"
        for x, s in ((0.3, "cw"), (0.1, "ccw"), (-0.1, "cw"), (-0.3, "ccw"))),
        "roll", 2),
    "zero axis": ("base: naviator\nrotors:\n  - {x_m: 0.2, y_m: 0.2, z_m: 0.0, spin: ccw, "
                  "axis: [0, 0, 0]}\n", "zero vector", 3),
    "unknown base": ("base: navigator\n", "did you mean naviator", 1),
    "base loop": ("base: loop.yaml\n", "loop back", 1),
    "bad rotor type field": ("base: naviator\nrotor_types:\n  t: {k_t: 1.0e-5}\n",
                             "did you mean k_t_m4", 3),
    "rotor type out of bounds": ("base: naviator\nrotor_types:\n  t: {k_t_m4: 5.0}\n",
                                 "outside", 3),
    "a spin that is a list": ("base: naviator\nrotors:\n  - {x_m: 0.2, y_m: 0.2, z_m: 0.0, "
                              "spin: [1]}\n", "spin [1]: cw or ccw", 3),
    "a name that is a number": ("base: naviator\n5: 3\n", "5: a field or declaration is "
                                "named by text", None),
    "unknown autopilot parameter": ("base: naviator\nautopilot:\n  CUT_BAND: 0.1\n",
                                    "did you mean CUT_BAND_M", 3),
}


@pytest.mark.parametrize("kind", sorted(BAD))
def test_a_bad_vehicle_file_is_refused_in_one_line(tmp_path, kind):
    text, says, line = BAD[kind]
    f = tmp_path / "loop.yaml"
    f.write_text(text)
    with pytest.raises(vehicles.VehicleError) as err:
        vehicles.load(f)
    msg = str(err.value)
    assert "\n" not in msg and says in msg, msg
    assert msg.startswith(f"{f}:{line}:" if line else f"{f}:"), msg


def test_every_rotor_spinning_one_way_is_refused_naming_the_yaw(tmp_path):
    f = tmp_path / "one-way.yaml"
    f.write_text("base: naviator\n" + QUAD.replace("spin: cw", "spin: ccw"))
    with pytest.raises(vehicles.VehicleError,
                       match=r"cannot command yaw apart from collective thrust.*spins ccw"):
        vehicles.load(f)


def test_a_file_of_values_only_is_over_the_default_vehicle(tmp_path):
    f = tmp_path / "light.yaml"
    f.write_text("mass_kg: 1.8\n")
    v = vehicles.load(f)
    assert v.values["mass_kg"] == 1.8 and v.rotors == vehicles.load().rotors


def test_a_name_that_is_neither_a_vehicle_nor_a_file():
    with pytest.raises(vehicles.VehicleError, match="did you mean naviator"):
        vehicles.load("naviatr")
    with pytest.raises(vehicles.VehicleError, match="no such vehicle file"):
        vehicles.load(str(Path("/nonexistent/v.yaml")))


def test_overrides_are_set_before_the_rotors_are_resolved(tmp_path):
    v = vehicles.load(overrides={"arm_length_m": 0.35, "column_gap_m": 0.2, "k_t_m4": 2.0e-5})
    a = math.radians(45.0)
    assert v.rotors[0].pos_frd_m == (0.35 * math.cos(a), 0.35 * math.sin(a), -0.1)  # an arm row
    assert all(r.type.k_t_m4 == 2.0e-5 for r in v.rotors)  # the main type's field
    assert v.decls["k_t_m4"].source == "override" and v.values["k_t_m4"] == 2.0e-5
    h = vehicles.load("hydrone", overrides={"k_q_m5": 3.0e-7, "arm_length_m": 0.4})
    assert h.rotor_types["thruster"].k_q_m5 == 4.0e-9  # set by the type: kept
    assert h.rotors[0].type.k_q_m5 == 3.0e-7 and h.rotors[0].pos_frd_m[0] == 0.197  # by position
    f = tmp_path / "light.yaml"
    f.write_text("mass_kg: 1.8\n")
    assert vehicles.load(f, overrides={"mass_kg": 1.9}).values["mass_kg"] == 1.9  # over the file
    with pytest.raises(vehicles.VehicleError,
                       match=r"mass_kgg: no such vehicle declaration; did you mean mass_kg\?; "
                             r"arm_length_m: -1.0 m is outside"):
        vehicles.load(overrides={"mass_kgg": 1.0, "arm_length_m": -1})


def test_a_name_another_parameter_file_declares_says_where_it_goes(tmp_path):
    f = tmp_path / "v.yaml"
    for text, said in (("water_depth_m: 3\n", r"v\.yaml:1: water_depth_m: not a declared "
                        r"parameter of params/vehicle\.yaml \(params/world\.yaml declares it: "
                        r"give it in a --world file\)"),
                       ("HGT_KP: 1.0\n", r"HGT_KP: not a declared parameter of params/vehicle"
                        r"\.yaml \(params/autopilot\.yaml declares it: give it under autopilot:"),
                       ("mass_kg: 2.1\nsite: {home_lat_deg: 10.0}\n",
                        r"v\.yaml:2: site: a group of params/world\.yaml \(home_lat_deg\)")):
        f.write_text(text)
        with pytest.raises(vehicles.VehicleError, match=said):
            vehicles.load(f)


def test_a_hull_that_floats_cannot_hold_a_depth_with_rotors_that_push_up(tmp_path):
    f = tmp_path / "floats.yaml"
    f.write_text("base: naviator\ng_water_m_s2: -1.0\n")
    v = vehicles.load(f)
    assert authority(v, "water").hover_fraction == float("inf")  # no rotor pushes down
    assert authority(v, "air").hover_fraction == authority(vehicles.load(), "air").hover_fraction
    f.write_text("base: naviator\ng_water_m_s2: -1.0\nrotors:\n" + "".join(
        f"  - {{arm_deg: {a}, layer: {layer}, spin: {s}, axis: [0, 0, {z}]}}\n"
        for a, layer, s, z in ((45, "upper", "ccw", -1), (-45, "upper", "cw", -1),
                               (-135, "upper", "ccw", -1), (135, "upper", "cw", -1),
                               (-45, "lower", "ccw", 1), (45, "lower", "cw", 1),
                               (135, "lower", "ccw", 1), (-135, "lower", "cw", 1))))
    assert authority(vehicles.load(f), "water").hover_fraction < 1.0  # the lower layer pushes down
