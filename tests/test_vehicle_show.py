"""`hauv-sitl vehicle show`: the resolved table and the authority per medium, the layout
drawn, a bad file refused in one line."""

from __future__ import annotations

import pytest

import vehicles
from sitl.cli import main


def test_show_prints_the_table_and_the_authority_of_every_shipped_vehicle(capsys):
    for name in vehicles.names():
        assert main(["vehicle", "show", name]) == 0
        out = capsys.readouterr().out
        v = vehicles.load(name)
        rows = [line for line in out.splitlines() if line[:5].strip().isdigit()]
        assert [int(r.split()[0]) for r in rows] == list(range(1, v.n_rotors + 1)), out
        assert f"mass {v.values['mass_kg']:g} kg" in out
        air = next(line for line in out.splitlines() if line.startswith("air "))
        assert 0.0 < float(air.split()[1]) < 1.0  # the hover fraction


def test_the_hydrone_layers_come_from_its_geometry(capsys):
    assert main(["vehicle", "show", "hydrone"]) == 0
    rows = [line.split() for line in capsys.readouterr().out.splitlines()
            if line[:5].strip().isdigit()]
    assert {r[-2]: r[-1] for r in rows} == {"main": "upper", "thruster": "lower"}


def test_plot_writes_the_layout(tmp_path, capsys):
    pytest.importorskip("matplotlib")
    png = tmp_path / "flat.png"
    assert main(["vehicle", "show", "flatquad", "--plot", str(png)]) == 0
    assert png.stat().st_size > 10_000 and f"plot: {png}" in capsys.readouterr().out


def test_a_bad_vehicle_is_one_line_exit_2(tmp_path, capsys):
    f = tmp_path / "bad.yaml"
    f.write_text("base: naviator\nmass_kg: -1\n")
    assert main(["vehicle", "show", str(f)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"{f}:2: mass_kg" in err
    assert main(["vehicle", "show", "navi"]) == 2
    assert "did you mean naviator" in capsys.readouterr().err
