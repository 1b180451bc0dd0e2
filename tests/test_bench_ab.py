"""hauv-sitl bench --against DIR: both checkouts' benches run alternately, each in its own
processes from its own root, and their text read back; a DIR that is no checkout is refused."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tarfile
from pathlib import Path

import pytest

from sitl.bench.ab import parse

ROOT = Path(__file__).resolve().parent.parent

# `hauv-sitl bench --repeats 1 --skip 4,5,6 --tick-seconds 2` of 494ce81 (the session's start),
# as it printed it: no CPU a frame, the air-only run as a real-time factor only
OLD = """machine: AMD EPYC, 2 logical CPUs, Python 3.11.7, pymavlink 2.4.50, native CRC (fastcrc)
vehicle: naviator (8 rotors)
lockstep processes: pinned to CPU 0; repeats 1, medians shown

hauv-sitl: uploaded 5 items from /tmp/hauv-bench-ndvqhbcw/stack.yaml
hauv-sitl: mission started
hauv-sitl: uploaded 3 items from /tmp/hauv-bench-ndvqhbcw/air.yaml
hauv-sitl: mission started
1. floor (bare pymavlink HIL echo):     7917 round trips/s   runs: 7917
2. full stack, lockstep at 400 Hz:      919 frames/s = 2.3x real time   runs: 2.3x
   target >= 15x: MISSES
   ratio to the floor: 0.12 (target >= 0.5: MISSES)
   air only (takeoff to 3 m, 10 m north, home to land): 3.1x real time   runs: 3.1x   (target >= 15x: MISSES)

3. per tick, in one process (2 s of takeoff, hover and a dive; us per frame):
   physics                120.8
   sensors                 51.1
   sim encode              27.5
   autopilot decode        49.7
   estimator               35.9
   modes and control       83.1
   allocation              19.5
   autopilot encode        15.6
   sim decode              30.7
   telemetry               22.3
   total                  456.1   (15x real time at 400 Hz leaves 167 us a frame for both processes and the link)

7. allocation over the corpus (32917 calls of the demo mission, cut on and off): median 12.7 us, p99 235.2 us a call   runs: 12.7/235.2
   targets median <= 25 us meets, p99 <= 120 us MISSES
"""  # noqa: E501


def test_an_older_bench_s_text_is_read_part_by_part():
    got, notes = parse(OLD)
    assert notes == []
    assert got.pop("floor") == 7917 and got.pop("stack fps") == 919 and got.pop("stack rtf") == 2.3
    assert got.pop("air rtf") == 3.1 and got.pop("air fps") == pytest.approx(1240.0)
    assert got.pop("alloc median us") == 12.7 and got.pop("alloc p99 us") == 235.2
    assert got.pop("tick physics") == 120.8 and got.pop("tick modes and control") == 83.1
    assert got.pop("tick total") == 456.1
    assert sorted(got) == ["tick allocation", "tick autopilot decode", "tick autopilot encode",
                           "tick estimator", "tick sensors", "tick sim decode", "tick sim encode",
                           "tick telemetry"]  # and no CPU a frame: that bench has none


def test_a_part_that_measured_nothing_is_said_not_guessed():
    text = ("2. full stack: the mission with a dive and a breach did not complete on flatquad: no "
            "real-time factor measured\n   air only (takeoff to 3 m, 10 m north, home to land): "
            "14.2x real time, 5690 frames/s   runs: 14.2x\n   air only, CPU a frame: "
            "hauv-autopilot 80.5 us, hauv-sim 50.25 us, together 130.8 of the 175.7 us of wall\n")
    got, notes = parse(text)
    assert got == {"air rtf": 14.2, "air fps": 5690.0, "air autopilot cpu us": 80.5,
                   "air sim cpu us": 50.25}
    assert notes == ["the mission with a dive and a breach did not complete on flatquad: no "
                     "real-time factor measured"]


def _bench(*args: str, timeout_s: float = 300.0) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.run([sys.executable, "-m", "sitl.cli", "bench", *args], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=timeout_s)


@pytest.mark.sitl  # part 3: the sim and the autopilot stepped together, on each side
def test_against_a_copy_of_this_checkout_both_sides_run_and_compare_near_one(tmp_path):
    if shutil.which("git") is None or not (ROOT / ".git").exists():
        pytest.skip("needs this checkout's git history for a copy of it")
    copy = tmp_path / "copy"
    copy.mkdir()
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", "HEAD", "sitl", "autopilot",
                              "sim", "hauv", "gcs", "params", "vehicles", "missions"],
                             capture_output=True, timeout=120, check=True).stdout
    (tmp_path / "copy.tar").write_bytes(archive)
    with tarfile.open(tmp_path / "copy.tar") as tar:
        tar.extractall(copy, filter="data")
    doc = tmp_path / "ab.json"
    r = _bench("--against", str(copy), "--skip", "1,2,4,5,6,7", "--tick-seconds", "2",
               "--repeats", "1", "--json", str(doc))
    out = r.stdout
    assert r.returncode == 0, out + r.stderr
    assert f"  this: {ROOT}" in out and f"  DIR:  {copy} (not a git work tree)" in out, out
    assert "run 1/2 this" in out and "run 2/2 DIR" in out, out
    row = next(line for line in out.splitlines() if line.startswith("   total "))
    this_us, dir_us, ratio = (float(x) for x in row.split()[1:4])
    assert this_us > 0 and dir_us > 0 and 0.4 < ratio < 2.5, out  # one machine, same code
    assert "  us: per tick " in out and "machine: " in out, out
    d = json.loads(doc.read_text())
    assert d["this"]["root"] == str(ROOT) and d["DIR"]["root"] == str(copy)
    assert [len(d[s]["runs"]) for s in ("this", "DIR")] == [1, 1]
    assert d["ratios"]["tick total"] == pytest.approx(this_us / dir_us, rel=0.01)


@pytest.mark.parametrize("what", ["empty", "missing", "half"])
def test_a_dir_that_is_not_a_checkout_is_refused_in_one_line(tmp_path, what):
    d = tmp_path / "x"
    if what != "missing":
        d.mkdir()
    if what == "half":
        (d / "sitl").mkdir()
        (d / "sitl" / "bench.py").write_text("")
    r = _bench("--against", str(d), "--repeats", "1", timeout_s=60)
    assert r.returncode == 2 and r.stdout == "", r.stdout + r.stderr
    why = ("no such folder" if what == "missing" else "not a checkout of hauv-sitl (no "
           + ("sitl/bench/cli.py or sitl/bench.py, " if what == "empty" else "")
           + "sitl/cli.py, sitl/launcher.py, autopilot/cli.py, sim/cli.py there)")
    assert r.stderr == f"hauv-sitl bench: --against {d}: {why}\n"


def test_json_alone_is_refused():
    r = _bench("--json", "x.json", timeout_s=60)
    assert r.returncode == 2 and r.stdout == ""
    assert r.stderr == "hauv-sitl bench: --json needs --against DIR\n"


def test_the_summary_gives_the_ratios_and_says_when_the_machine_moved_too_much():
    from sitl.bench.ab import summary
    a = {"stack fps": 6000.0, "air fps": 6600.0, "tick total": 120.0, "floor": 9000.0,
         "stack ratio": 0.6, "stack autopilot cpu us": 50.0}
    b = {"stack fps": 5000.0, "air fps": 6000.0, "tick total": 150.0, "floor": 9100.0,
         "stack ratio": 0.5}
    quiet = summary(a, b, [9000.0, 9100.0, 8900.0])
    assert quiet[1:] == ["  frames/s: full stack (the dive) 1.200, air only 1.100",
                         "  us: per tick 0.800",  # DIR has no CPU a frame: no ratio of it
                         "  share of the session's floor (the dive): this 0.600, DIR 0.500",
                         "  floor 0.989 (the same pymavlink code on both sides: how far the "
                         "machine moved between their runs)"]
    busy = summary(a, b, [9000.0, 6000.0])
    assert busy[:-1] == quiet and busy[-1].startswith(
        "  the machine was busy: the floor ran 6000 to 9000 round trips/s across the runs (1.50x)")
