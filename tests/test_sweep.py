"""hauv-sitl sweep: refused input at once (a mission file's errors as hauv-gcs says them),
draws that belong to their run, the truth figures, and the same runs.csv on one worker, two,
or an existing Dask cluster, matching the two-process SITL flown with the same seed."""

from __future__ import annotations

import contextlib
import csv
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from sitl.launcher import free_tcp_port
from sitl.sweep import cli as sweep
from sitl.sweep.campaign import RunSpec, Vary, draw, fly
from sitl.sweep.truthtrack import TruthTrack, from_log
from tests.helpers.sitlproc import end, free_instance

ROOT = Path(__file__).resolve().parents[1]
SHORT = """mission:
  - takeoff: {alt: 0.8}
  - waypoint: {north: 2, east: 0, alt: 0.8}
  - waypoint: {north: 2, east: 0, alt: -0.4}
  - waypoint: {north: 2, east: 0, alt: 0.8}
  - rtl: {}
"""  # a dive and a breach 2 m off the pad, home to land: about 19 s of sim time


def refused(capsys, *args: str) -> str:
    assert sweep.main([str(ROOT / "missions" / "naviator.yaml"), *args]) == 2
    return capsys.readouterr().err


def test_unknown_and_out_of_bounds_vary_are_refused_at_once(capsys):
    err = refused(capsys, "--vary", "mass_kgg=1:2")
    assert "mass_kgg: not a declared parameter" in err and "did you mean mass_kg" in err
    err = refused(capsys, "--vary", "mass_kg=0.05:3")
    assert "outside the declared bounds" in err
    assert "params/vehicle.yaml with bounds [0.1, 50] kg" in err
    err = refused(capsys, "--vary", "CUT_BAND_M=0.1:0.05")
    assert "LO <= HI" in err and "[0, 1] m" in err
    assert "whole number" in refused(capsys, "--vary", "CUT_ENABLE=0:0.5")
    assert "NAME=LO:HI" in refused(capsys, "--vary", "mass_kg")
    assert "need 0.2 <= LO <= HI <= 10 m" in refused(capsys, "--vary", "mission_depth_m=0:2")
    assert "did you mean mission_depth_m" in refused(capsys, "--vary", "mission_depth=1:2")
    assert "given twice" in refused(capsys, "--vary", "mass_kg=1:2", "--vary", "mass_kg=2:3")
    assert sweep.main(["no-such-mission.yaml"]) == 2
    assert "no such file" in capsys.readouterr().err


MALFORMED = "mission:\n  - takeoff: {alt: 1}\n  - waypoint: {north: 1, east: 2\n  - rtl: {}\n"
FAR = "mission:\n  - takeoff: {alt: 1}\n  - waypoint: {north: 90000, east: 0, alt: 1}\n" \
      "  - rtl: {}\n"
BAD_WPL = "QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t40.5215\t-74.4613\t20\t1\n1\t0\t3\t22\n"


@pytest.mark.parametrize("name,text", [("malformed.yaml", MALFORMED), ("far.yaml", FAR),
                                       ("bad.waypoints", BAD_WPL)])
def test_mission_file_errors_read_as_hauv_gcs_says_them(tmp_path, capsys, name, text):
    """file:line: reason, once, on one line: what hauv-gcs says before an upload."""
    import params
    from gcs.actions import read_mission
    from gcs.client import GcsError
    from hauv import mission as msn
    path = tmp_path / name
    path.write_text(text)
    site = msn.site_from_values({n: d.value for n, d in params.load("world").items()})
    with pytest.raises(GcsError) as gcs:
        read_mission(str(path), site)
    assert sweep.main([str(path), "--runs", "1"]) == 2
    err = capsys.readouterr().err
    assert err == f"hauv-sitl sweep: {gcs.value}\n"
    assert err.count(str(path)) == 1 and f"{path}:" in err


def test_each_run_draws_its_own_values_and_a_new_vary_changes_no_other_draw():
    mass = Vary("mass_kg", 1.8, 2.2, "vehicle")
    cut = Vary("CUT_ENABLE", 0, 1, "autopilot", is_int=True)
    a = [draw(RunSpec("", "m.yaml", 7, k, (mass,))) for k in range(20)]
    b = [draw(RunSpec("", "m.yaml", 7, k, (cut, mass))) for k in range(20)]
    assert a == [draw(RunSpec("", "m.yaml", 7, k, (mass,))) for k in range(20)]
    assert len({d.seed for d in a}) == 20
    for x, y in zip(a, b):
        assert (x.seed, x.start_s) == (y.seed, y.start_s)
        assert dict(x.values)["mass_kg"] == dict(y.values)["mass_kg"]
        assert 1.8 <= dict(x.values)["mass_kg"] <= 2.2
        assert 2.0 <= x.start_s <= 6.0
    assert {dict(y.values)["CUT_ENABLE"] for y in b} == {0.0, 1.0}
    assert draw(RunSpec("", "m.yaml", 8, 0)).seed != a[0].seed


def test_truth_figures_name_the_first_dive_and_breach_from_their_first_touch():
    t = TruthTrack()
    dry, wet = [0.0] * 8, [1.0] * 8
    half = [1.0] * 4 + [0.0] * 4
    cur = [2.0] * 8
    samples = ([(0.0, -1.0, 1.0, dry)]
               + [(0.1, -0.05, 3.0, half), (0.2, -0.05, 2.0, dry)]  # a crest touches, falls
               + [(0.5, 0.0, 4.0, half), (0.8, 0.5, 2.0, wet)]  # and it goes through
               + [(1.0, 0.4, 9.0, half), (1.05, 0.5, 1.0, wet)]  # a trough bares a rotor
               + [(2.0, 1.3, 70.0, wet)]  # cruising pitched under water: not a crossing
               + [(5.0, 0.2, 5.0, half), (5.1, 0.1, 179.0, half), (5.4, 0.4, 4.0, wet)]
               + [(6.0, 0.2, 6.0, half), (6.8, -0.5, 7.0, dry)]  # fell back, then out
               + [(9.0, -0.6, 1.0, dry), (10.0, -0.05, 2.0, half), (10.1, -0.3, 1.0, dry),
                  (12.0, -0.5, 1.0, dry)]  # a touch and nothing after it
               + [(14.0, 0.0, 2.0, half)])
    for ts, depth, tilt, w in samples:
        t.feed(ts, depth, tilt, w, cur)
    f = t.figures()
    kinds = [(c.kind, c.start_s, c.end_s, c.open) for c in f.crossings]
    assert kinds == [("dive", 0.1, 1.05, False), ("breach", 5.0, 6.8, False),
                     ("dive", 10.0, 10.1, False), ("dive", 14.0, 14.0, True)]
    assert f.dive_crossing_s == pytest.approx(0.95) and f.dive_tilt_deg == 9.0
    assert f.breach_crossing_s == pytest.approx(1.8) and f.breach_tilt_deg == 179.0
    assert f.max_depth_m == 1.3 and f.peak_current_a == 2.0
    assert f.dive_reversal_m == 0.0 and f.breach_reversal_m == pytest.approx(0.3)  # fell back


def test_the_runs_own_summary_counts_crossings_as_the_sweep_does(tmp_path):
    """hauv-sitl's summary of a truth log: a crest's touch and the dive 0.3 s after it are
    one crossing from the touch (the truth log's raw spans are two), as runs.csv says."""
    from sim.truthlog import columns, crossings, read
    from sitl.cli import summary
    path = tmp_path / "t-truth.csv"
    with path.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(columns(8))
        dry, wet, half = [0.0] * 8, [1.0] * 8, [1.0] * 4 + [0.0] * 4
        for t, up, tilt, media in ((0.0, 1.0, 1.0, dry), (0.1, 0.05, 3.0, half),  # a touch
                                   (0.2, 0.05, 2.0, dry), (0.5, 0.0, 4.0, [0.5] * 8),  # dive
                                   (0.8, -0.5, 2.0, wet), (1.0, -0.6, 1.0, wet)):
            rotors = [x for k in range(8) for x in (100.0, 1.0, media[k], -up)]
            w.writerow([t, 5.0, 0.0, up, tilt, 0.0, 0.0, 0, 0, 0, 0, 0, 1, *rotors, 0.0])
    assert len(crossings(read(path))) == 2
    line = summary(path).splitlines()[0]
    assert line.endswith("crossings: dive 0.70 s at 0.1 s (tilt 4.0 deg)"), line


def test_flight_draws_turn_the_mission_and_set_its_depth():
    from hauv import mission as msn
    from hauv import missionfile as mf
    from sitl.sweep.draws import shape
    site = msn.Site(40.5215, -74.4613, 20.0)
    items = mf.parse_yaml(SHORT, site)
    out = shape(items, site, {"mission_bearing_deg": 90.0, "mission_depth_m": 1.7})
    where = [msn.local_target(it, site) for it in out]
    assert where[0][2] == pytest.approx(0.8)  # the takeoff: here, its height kept
    for (n, e, h), h0 in zip(where[1:4], (0.8, -1.7, 0.8), strict=True):
        assert (n, e, h) == (pytest.approx(0.0, abs=1e-6), pytest.approx(2.0), pytest.approx(h0))
    assert out[4] == items[4]  # rtl
    assert shape(items, site, {}) == items


def two_rows():
    """A campaign of five runs varying the mass, and two rows of it (one failed)."""
    from sitl.sweep import out as so
    from sitl.sweep.campaign import RunRow
    from sitl.sweep.truthtrack import Figures
    mass = Vary("mass_kg", 1.8, 2.2, "vehicle")
    c = so.Campaign("m.yaml", 5, 3, (mass,), 150.0, "hauv-sitl sweep m.yaml")
    rows = [RunRow(0, 11, True, "", Figures(0.4125, 0.46, 1.25, 2.5, 1.3755, 4.5), 66.1, 9.5,
                   (("mass_kg", 1.9123456789012345),)),
            RunRow(3, 12, False, 'sim-time limit 150 s reached: "a, b"',
                   Figures(0.37, None, 1.0, None, 0.04, None), 150.0, 21.0,
                   (("mass_kg", 2.1),))]
    return c, rows


def test_a_stopped_campaign_is_read_back_to_resume_it(tmp_path):
    from sitl.sweep import out as so
    c, rows = two_rows()
    so.write_csv(tmp_path / "runs.csv", rows, c.vary)
    so.write_json(tmp_path / "summary.json", so.summary(rows, c, 30.0, "2 workers", True))
    back, wall_s = so.read_rows(tmp_path, c)
    assert back == rows and wall_s == 30.0
    with pytest.raises(ValueError, match="another campaign"):
        so.read_rows(tmp_path, so.Campaign("m.yaml", 5, 4, (c.vary[0],), 150.0, ""))


def test_a_second_stop_while_the_outputs_are_written_loses_no_row(tmp_path, monkeypatch,
                                                                  capsys):
    """Ctrl-C (or SIGTERM) while runs.csv is written waits for it and skips the plot; while
    the plot is drawn, skips the plot: the rows and the summary are written, exit 130."""
    import sitl.sweep.plot
    from sitl.sweep import out as so
    c, rows = two_rows()
    write_csv = so.write_csv
    for sig in (signal.SIGINT, signal.SIGTERM):
        out = tmp_path / sig.name

        def stopped_midway(*args, sig=sig):
            os.kill(os.getpid(), sig)  # delivered here, in the middle of the writing
            write_csv(*args)
        monkeypatch.setattr(so, "write_csv", stopped_midway)
        assert sweep.write_outputs(rows, c, 30.0, "1 local worker", True, out) == 130
        assert "writing the 2 rows first" in capsys.readouterr().err
        assert so.read_rows(out, c) == (rows, 30.0) and not (out / "summary.png").exists()
    monkeypatch.setattr(so, "write_csv", write_csv)

    def ctrl_c(*_args):
        raise KeyboardInterrupt
    monkeypatch.setattr(sitl.sweep.plot, "plot", ctrl_c)
    out = tmp_path / "plot"
    assert sweep.write_outputs(rows, c, 30.0, "1 local worker", False, out) == 130
    assert "stopped while drawing summary.png: not drawn" in capsys.readouterr().err
    assert so.read_rows(out, c) == (rows, 30.0) and not (out / "summary.png").exists()


def csv_rows(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as f:
        return list(csv.DictReader(f))


def but_wall(rows: list[dict[str, str]]) -> list[dict[str, str]]:
    return [{k: v for k, v in r.items() if k != "wall_s"} for r in rows]


def hauv_sitl(*args: str, timeout_s: float = 120.0) -> str:
    """`hauv-sitl ARGS` as a process in its own session, its output; it must exit 0. The
    processes it starts (Dask workers, the SITL's two) are ended with it, by its process
    group, even when the test fails."""
    p = subprocess.Popen([sys.executable, "-m", "sitl.cli", *args], stdout=subprocess.PIPE,
                         stderr=subprocess.STDOUT, text=True, cwd=ROOT, start_new_session=True)
    try:
        text, _ = p.communicate(timeout=timeout_s)
    finally:
        if p.poll() is None:
            for sig in (signal.SIGTERM, signal.SIGKILL):
                with contextlib.suppress(ProcessLookupError):
                    os.killpg(p.pid, sig)
                with contextlib.suppress(subprocess.TimeoutExpired):
                    p.wait(timeout=10)
                    break
    assert p.returncode == 0, text
    return text


def run_sweep(out: Path, mission: Path, *extra: str) -> str:
    return hauv_sitl("sweep", str(mission), "--runs", "2", "--seed", "5", "--vary",
                     "mass_kg=1.9:2.1", "--out", str(out), *extra)


def dask_cluster(tmp: Path) -> tuple[str, list[subprocess.Popen]]:
    """`dask scheduler` and two `dask worker` processes on loopback (wait_registered: until
    they are up)."""
    port = free_tcp_port()
    addr = f"tcp://127.0.0.1:{port}"
    dask = str(Path(sys.executable).with_name("dask"))
    procs = [subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port", str(port),
                               "--no-dashboard"], stdout=subprocess.DEVNULL,
                              stderr=(tmp / "scheduler.log").open("w"), cwd=ROOT)]
    logs = [tmp / f"worker{k}.log" for k in range(2)]
    for log in logs:
        procs.append(subprocess.Popen(
            [dask, "worker", addr, "--nthreads", "1",
             "--no-dashboard", "--no-nanny", "--host", "127.0.0.1"],
            stdout=subprocess.DEVNULL, stderr=log.open("w"), cwd=ROOT))
    return addr, procs


def wait_registered(tmp: Path, procs: list[subprocess.Popen]) -> None:
    """Until both workers say they have registered with the scheduler (60 s at most)."""
    end_t = time.monotonic() + 60.0
    logs = [tmp / f"worker{k}.log" for k in range(2)]
    while not all("Registered to" in log.read_text() for log in logs):
        assert time.monotonic() < end_t, "the Dask workers did not register within 60 s"
        assert all(p.poll() is None for p in procs), (tmp / "scheduler.log").read_text()
        time.sleep(0.1)


@pytest.mark.sitl
def test_runs_are_identical_on_one_local_worker_and_on_an_existing_two_worker_cluster(
        tmp_path):
    mission = tmp_path / "short.yaml"
    mission.write_text(SHORT)
    addr, procs = dask_cluster(tmp_path)  # it boots while the first campaign flies
    try:
        text = run_sweep(tmp_path / "w1", mission, "--workers", "1")
        assert "2/2 runs completed" in text and "summary.png" in text
        wait_registered(tmp_path, procs)
        text = run_sweep(tmp_path / "ext", mission, "--scheduler", addr, "--no-plot")
        assert f"scheduler {addr}, 2 workers" in text
    finally:
        for p in procs:
            end(p, 10.0)
    one = csv_rows(tmp_path / "w1" / "runs.csv")
    from sitl.sweep.out import NAV_FIGURES  # the figures added after the older columns
    assert list(one[0])[-8:] == ["sim_s", "wall_s", *NAV_FIGURES, "mass_kg"]
    assert all(r["completed"] == "1" for r in one)
    assert but_wall(csv_rows(tmp_path / "ext" / "runs.csv")) == but_wall(one)
    assert (tmp_path / "w1" / "summary.json").stat().st_size > 0
    assert (tmp_path / "w1" / "summary.png").stat().st_size > 10_000


@pytest.mark.sitl
def test_a_sweep_run_matches_the_two_process_sitl_with_its_seed(tmp_path):
    """The run as a sweep's worker flies it (in this process), and hauv-sitl with its seed."""
    from sim.truthlog import read
    mission = tmp_path / "short.yaml"
    mission.write_text(SHORT)
    row = fly(RunSpec(SHORT, "short.yaml", 5, 0))
    assert row.completed, row.reason
    hauv_sitl("--mission", str(mission), "--auto", "--seed", str(row.seed), "--speedup", "0",
              "--instance", str(free_instance()), "--log-dir", str(tmp_path / "two"))
    mine, theirs = row.figures, from_log(read(next((tmp_path / "two").glob("*-truth.csv"))))
    for name in ("dive_crossing_s", "breach_crossing_s"):
        assert abs(getattr(mine, name) - getattr(theirs, name)) < 0.1, (name, mine, theirs)
    assert abs(mine.max_depth_m - theirs.max_depth_m) < 0.05, (mine, theirs)
