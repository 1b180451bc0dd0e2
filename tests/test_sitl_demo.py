"""The README's main job: `hauv-sitl --demo` flies the paper's mission with both processes and
writes a tlog (readable by pymavlink), the truth log, a plot when matplotlib is there, and a
summary; exit 0 only because the mission completed."""

import re
import subprocess
import sys

import pytest
from pymavlink import mavutil

pytestmark = pytest.mark.sitl


def test_hauv_sitl_demo_flies_the_mission_and_writes_its_logs(tmp_path):
    r = subprocess.run([sys.executable, "-m", "sitl.cli", "--demo", "--log-dir", str(tmp_path)],
                       capture_output=True, text=True, timeout=400)  # it sends to no GCS port
    assert r.returncode == 0, r.stdout + r.stderr
    assert "mission: 7/7 items" in r.stdout and "crossings:" in r.stdout
    speed = re.search(r"^speed: ([\d.]+) s of sim time in ([\d.]+) s of wall time, ([\d.]+)x "
                      r"real time", r.stdout, re.M)
    assert speed and abs(float(speed.group(1)) / float(speed.group(2))
                         - float(speed.group(3))) < 0.1, r.stdout
    tlog = next(tmp_path.glob("*.tlog"))
    log = mavutil.mavlink_connection(str(tlog), dialect="development")
    types = set()
    while (m := log.recv_match()) is not None:
        types.add(m.get_type())
    assert {"HEARTBEAT", "ATTITUDE", "GLOBAL_POSITION_INT", "STATUSTEXT"} <= types
    assert next(tmp_path.glob("*-truth.csv")).stat().st_size > 10_000
    png = next(tmp_path.glob("demo-*.png"))  # matplotlib comes with the test extra
    assert png.stat().st_size > 50_000 and f"plot:  {png}" in r.stdout
