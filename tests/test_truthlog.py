"""The truth log's motor columns (numbered from 1, as ArduPilot's and QGroundControl's motors
are), old logs numbered from 0 read under the new names, and the plot's current panel telling
the rotors touching the water from the dry ones."""

from __future__ import annotations

import csv

import pytest

from sim.truthlog import (
    CURRENT_PEAK,
    OMEGA,
    WET,
    columns,
    crossings,
    read,
    rotor_column,
    rotor_count,
)


def test_the_motor_columns_count_from_one():
    cols = columns(8)
    assert [c for c in cols if c.startswith("omega")] == [f"omega{n}_rad_s" for n in range(1, 9)]
    assert rotor_column(WET, 0) == "wet1" and rotor_column(CURRENT_PEAK, 7) == "current_peak8_a"
    assert "wet0" not in cols and "omega0_rad_s" not in cols and cols[-1] == "surface_up_m"


def test_a_log_numbered_from_zero_reads_under_the_new_names(tmp_path):
    head = [c.replace("1", "0").replace("2", "1") if c.startswith(("omega", "current", "wet",
                                                                   "depth")) else c
            for c in columns(2)]
    assert "wet0" in head and "omega1_rad_s" in head  # as the releases before wrote it
    path = tmp_path / "old.csv"
    with path.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(head)
        w.writerow([str(float(k)) for k in range(len(head))])
    log = read(path)
    assert list(log) == columns(2) and rotor_count(log) == 2
    assert log[rotor_column(OMEGA, 0)] == [float(head.index("omega0_rad_s"))]


def _log(rows: list[tuple[float, float, float, float]]) -> dict[str, list[float]]:
    """Two rotors: rows of (wet 1, wet 2, current 1, current 2), 0.1 s apart."""
    log: dict[str, list[float]] = {c: [0.0] * len(rows) for c in columns(2)}
    for k, (w1, w2, c1, c2) in enumerate(rows):
        log["t_s"][k] = 0.1 * k
        log["wet1"][k], log["wet2"][k] = w1, w2
        log["current_peak1_a"][k], log["current_peak2_a"][k] = c1, c2
    return log


def test_the_current_panel_tells_the_wet_rotors_from_the_dry():
    pytest.importorskip("matplotlib")
    from sim.plot import current_split, figure

    # rotor 2 crosses (cut: 1.5 A) while rotor 1, dry, spins up to the ESC's 25 A
    log = _log([(0, 0, 4, 4), (0, 0.5, 25, 1.5), (0, 1, 25, 1.2), (0, 1, 4, 0.5),
                (0, 0, 4, 0.3)])
    touching, dry = current_split(log)
    assert dry == [4, 25, 25, 4, 4]
    assert touching == [0, 1.5, 1.2, 0.5, 0.3]  # the row after a wet one still touches
    assert crossings(log)
    import matplotlib.pyplot as plt
    fig = figure(log, "t")
    try:
        labels = [t.get_text() for t in fig.axes[-1].get_legend().get_texts()]
    finally:
        plt.close(fig)
    assert any("dry rotors" in s for s in labels)
    assert any("touching the water" in s and "at most 1.5 A" in s for s in labels), labels
