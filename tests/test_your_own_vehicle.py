"""docs/your-own-vehicle.md: its six-arm example, copied out of the page, loads and
flies the paper's five stages through the hauv_sitl fixture (vehicle= in the marker, both
processes in lockstep) with both crossings within 1.5 s; its table of rotor-type fields is
the declarations'."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

import missions
import params
import vehicles

PAGE = Path(__file__).resolve().parents[1] / "docs" / "your-own-vehicle.md"


def section() -> str:
    """The page's text: the example, the tables and what the autopilot derives."""
    text = PAGE.read_text()
    assert text.startswith("# Your own vehicle"), text[:60]
    return text


def example(tmp: Path) -> Path:
    """The page's example vehicle file, written to tmp as sixarm.yaml."""
    block = re.search(r"```yaml\n(.*?)```", section(), re.S)
    assert block, "no yaml block in docs/your-own-vehicle.md"
    f = tmp / "sixarm.yaml"
    f.write_text(block.group(1))
    return f


def test_the_example_is_a_twelve_rotor_coaxial_vehicle(tmp_path):
    v = vehicles.load(example(tmp_path))
    assert v.n_rotors == 12 and v.files[0] == str(vehicles.path("naviator"))
    assert {r.layer for r in v.rotors} == {"upper", "lower"}
    assert v.values["mass_kg"] == 2.6


def test_the_rotor_type_table_is_the_declarations():
    decls = params.load("vehicle")
    rows = {m.group(1): (m.group(2).strip(), m.group(3).strip())
            for m in re.finditer(r"^\| `(\w+)` \| ([^|]+) \| ([^|]+) \|", section(), re.M)}
    for name in vehicles.ROTOR_FIELDS:
        unit, default = rows[name]
        assert unit == decls[name].unit and float(default) == decls[name].value, name


@pytest.mark.sitl
def test_the_example_flies_the_five_stages(tmp_path):
    from gcs.actions import up_m
    from sim.model import load_config
    from sim.truthlog import pad_reach_m, read
    from sitl.harness import HauvSitl
    from sitl.sweep.truthtrack import from_log
    six = example(tmp_path)
    with HauvSitl(tmp_path / "sitl", seed=2, vehicle=six) as sitl:
        v = sitl.vehicle
        v.upload(missions.path("naviator"))
        v.start_mission()
        under = []

        def climbed_out() -> bool:  # the five stages flown: under water, then back up in the
            height = up_m(v.client)  # air climbing to the mission's 1.5 m (the rest is the
            under.append(height < -1.0)  # way home)
            return any(under) and height > 1.4
        v.client.wait(climbed_out, "the climb after the breach", timeout_s=150.0)
        assert v.status().mode == "AUTO" and len(v.status().wet) == 12
    f = from_log(read(sitl.logs.truth), pad_reach_m(load_config(vehicle_file=six).model))
    print(f"six arms: dive {f.dive_crossing_s:.2f} s, breach {f.breach_crossing_s:.2f} s, "
          f"deepest {f.max_depth_m:.2f} m")
    assert [c.kind for c in f.crossings] == ["dive", "breach"] and not f.crossings[-1].open
    assert f.dive_crossing_s is not None and f.dive_crossing_s <= 1.5
    assert f.breach_crossing_s is not None and f.breach_crossing_s <= 1.5
    assert f.max_depth_m > 1.0


@pytest.mark.hauv_sitl(vehicle="flatquad")
def test_the_marker_takes_a_vehicle(hauv_sitl):
    assert len(hauv_sitl.vehicle.status().wet) == 4
    assert len(hauv_sitl.truth().omega_rad_s) == 4


@pytest.mark.sitl
def test_a_flat_quad_cannot_breach_and_says_why(tmp_path):
    """The paper's argument: with one layer no rotor is clear of the surface while the others
    cross, so the cut slows them all at once and the breach never leaves the water. The
    crossing timeout sends it back under water, and hauv-sitl --auto ends there, naming it.
    The mission is the naviator's without its cruise: the breach climbs from the dive's depth
    held still and upright, as the naviator's does from the end of its cruise."""
    import subprocess
    import sys

    from tests.helpers.sitlproc import free_instance
    mission = tmp_path / "dive-and-breach.yaml"
    mission.write_text("mission:\n  - takeoff: {alt: 1.0}\n"
                       "  - waypoint: {north: 4, east: 0, alt: 1.0}\n"
                       "  - waypoint: {north: 4, east: 0, alt: -1.35}\n"
                       "  - loiter: {seconds: 2}\n"
                       "  - waypoint: {north: 4, east: 0, alt: 1.5}\n  - rtl: {}\n")
    r = subprocess.run([sys.executable, "-m", "sitl.cli", "--vehicle", "flatquad",
                        "--mission", str(mission), "--auto", "--speedup", "0",
                        "--instance", str(free_instance()), "--log-dir", str(tmp_path),
                        "--timeout", "120"], capture_output=True, text=True, timeout=180)
    assert r.returncode == 1, r.stdout + r.stderr
    line = next(x for x in r.stdout.splitlines() if x.startswith("mission:"))
    assert "NOT completed (the vehicle left AUTO for DIVE: Failsafe: surface crossing not " \
           "done in 4 s (to the air: 4 of 4 rotors still wet" in line, line
    assert "crossings: dive" in r.stdout  # it dived: the dive works with one layer
