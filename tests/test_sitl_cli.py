"""hauv-sitl as a process: `--mission FILE --auto` uploads over MAVLink, flies and reports;
SIGTERM, and kill -9 of hauv-sitl itself, end both children; each run keeps its own logs and
a run that flies itself sends to no ground-station port; a port in use and bad flags are
named, with a non-zero exit."""

import os
import re
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from hauv.ports import Ports
from sitl.launcher import claim_name
from tests.helpers.sitlproc import Lines, Sitl, free_instance

pytestmark = pytest.mark.sitl


def sitl(*args: str, timeout_s: float = 300.0) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "sitl.cli", *args], capture_output=True,
                          text=True, timeout=timeout_s)


def test_mission_auto_uploads_flies_and_reports(tmp_path):
    plan = tmp_path / "hop.yaml"
    plan.write_text("mission:\n  - takeoff: {alt: 1.2}\n"
                    "  - waypoint: {north: 3, east: 0, alt: -0.6}\n  - rtl: {}\n")
    n = free_instance()
    listeners = []  # where a ground station and an API of instance n would listen
    for port in (Ports(n).gcs, Ports(n).api):
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        sock.bind(("127.0.0.1", port))
        sock.setblocking(False)
        listeners.append(sock)
    try:
        r = sitl("--mission", str(plan), "--auto", "--speedup", "0", "--instance", str(n),
                 "--log-dir", str(tmp_path / "logs"))
        heard = 0
        for sock in listeners:
            while True:
                try:
                    sock.recv(65535)
                except BlockingIOError:
                    break
                heard += 1
    finally:
        for sock in listeners:
            sock.close()
    assert r.returncode == 0, r.stdout + r.stderr
    assert heard == 0  # a run that flies itself sends only where --out asks
    assert "uploaded 3 items" in r.stdout and "mission: 3/3 items, completed" in r.stdout
    assert "under water" in r.stdout  # the waypoint at 0.6 m depth
    assert list((tmp_path / "logs").glob("hop-*.tlog"))
    bad = tmp_path / "bad.yaml"
    bad.write_text("mission:\n  - waypoint: {north: 3, alt: -60}\n")  # below the pool floor
    r = sitl("--mission", str(bad), "--auto", "--speedup", "0", "--instance",
             str(free_instance()), "--log-dir", str(tmp_path / "logs2"))
    assert r.returncode == 2 and "item 0: NAV_WAYPOINT: depth 60.00 m is below the 2.70 m " \
        "allowed" in r.stderr, r.stderr  # read against the world's pool before any start
    assert not list((tmp_path / "logs2").glob("*.tlog"))


def test_sigterm_ends_both_children(tmp_path):
    s = Sitl(tmp_path / "logs", "--out", "udp:127.0.0.1:9")
    try:
        assert all(_alive(pid) for pid in s.child_pids)
        banner = "\n".join(s.lines.seen)  # it names every way in and every file
        assert re.search(r"the autopilot's GCS socket: udp 127\.0\.0\.1:\d+", banner), banner
        assert "also sending to (--out): udp:127.0.0.1:9" in banner
        s.lines.expect(r"logs: \S+\.tlog, \S+-truth\.csv, \S+-autopilot\.log, \S+-sim\.log",
                       10.0)
        watch = subprocess.Popen(  # a ground station watching it go: the link shown lost
            [sys.executable, "-m", "gcs.cli", "--connect", f"udpin:127.0.0.1:{s.ports.gcs}",
             "watch", "--every", "0.3", "--seconds", "4.5"], stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT, text=True)
        seen = Lines(watch)
        seen.expect(r"^mode ", 15.0)  # its first block: connected, modes known
        os.kill(s.proc.pid, signal.SIGTERM)
        s.proc.wait(timeout=30)
        end = time.monotonic() + 10
        while any(_alive(pid) for pid in s.child_pids) and time.monotonic() < end:
            time.sleep(0.1)
        assert not any(_alive(pid) for pid in s.child_pids)
        assert "both processes ended" in "\n".join(s.lines.drain(1.0))
        seen.expect(r"^LINK LOST: nothing from the vehicle for 2 s; as of then:", 10.0)
        assert watch.wait(timeout=20) == 0
    finally:
        s.close()


def test_kill_9_of_hauv_sitl_ends_both_children(tmp_path):
    s = Sitl(tmp_path / "logs")
    try:
        assert all(_alive(pid) for pid in s.child_pids)
        os.kill(s.proc.pid, signal.SIGKILL)  # no handler runs: the children must see it
        s.proc.wait(timeout=30)
        end = time.monotonic() + 10
        while any(_alive(pid) for pid in s.child_pids) and time.monotonic() < end:
            time.sleep(0.1)
        assert not any(_alive(pid) for pid in s.child_pids)
    finally:
        s.close()


def test_two_runs_started_in_the_same_second_keep_their_own_logs(tmp_path):
    names = [claim_name(tmp_path, "demo-20261216-183327") for _ in range(3)]
    assert names == ["demo-20261216-183327", "demo-20261216-183327-2",
                     "demo-20261216-183327-3"]
    assert len(list(tmp_path.glob("*.tlog"))) == 3


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split(")")[-1].split()[0] != "Z"
    except FileNotFoundError:
        return False


def test_a_port_in_use_and_bad_flags_are_named(tmp_path):
    n = free_instance()
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as taken:
        taken.bind(("127.0.0.1", Ports(n).sim))
        r = sitl("--instance", str(n), "--log-dir", str(tmp_path), timeout_s=60)
    assert r.returncode == 1
    assert f"cannot listen for the simulator on udpin:127.0.0.1:{Ports(n).sim}" in r.stderr
    r = sitl("--auto", timeout_s=60)
    assert r.returncode == 2 and "--auto needs --mission FILE" in r.stderr
    r = sitl("--mission", str(tmp_path / "nope.yaml"), "--auto", timeout_s=60)
    assert r.returncode == 2 and "no such file" in r.stderr
    r = sitl("--instance", "120", timeout_s=60)
    assert r.returncode == 2 and "--instance must be 0 to 99" in r.stderr
    a_file = tmp_path / "a-file"
    a_file.write_text("")
    junk = tmp_path / "junk.txt"
    junk.write_text("not a mission\n")
    broken = tmp_path / "broken.yaml"
    broken.write_text("HGT_KP: [1\n")  # PyYAML's complaint took six lines
    wrong = tmp_path / "wrong.yaml"
    wrong.write_text("HGT_KP: 999\n")
    for flags, said in ((["--log-dir", str(a_file)], "cannot write logs in --log-dir"),
                        (["--log-dir", "/proc/no-such-dir"], "cannot write logs in --log-dir"),
                        (["--duration", "-1"], "--duration must be"),
                        (["--timeout", "-5"], "--timeout must be"),
                        (["--sysid", "0"], "--sysid must be 1 to 250"),
                        (["--params", str(broken)], f"{broken}:2:1: not valid YAML: did not"),
                        (["--params", str(wrong)], "HGT_KP"),
                        (["--mission", str(junk), "--auto"],
                         f"{junk}: expected a top-level `mission:` list of items")):
        r = sitl(*flags, "--instance", str(n), timeout_s=60)  # refused before any start
        assert r.returncode == 2 and said in r.stderr and "Traceback" not in r.stderr, flags
        assert len(r.stderr.strip().splitlines()) == 1, r.stderr


def test_a_run_that_ends_at_its_duration_says_so_and_where_its_logs_are(tmp_path):
    r = sitl("--duration", "1", "--speedup", "0", "--instance", str(free_instance()),
             "--log-dir", str(tmp_path), timeout_s=120)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "hauv-sitl: stopped after --duration 1 s of sim time; both processes ended" \
        in r.stderr, r.stderr
    paths = dict(re.findall(r"^(tlog|truth|logs):\s+(.+)$", r.stdout, re.M))
    assert set(paths) == {"tlog", "truth", "logs"}, r.stdout  # as a SIGTERM's closing lines
    assert all(Path(p).is_file() for p in (paths["tlog"], paths["truth"],
                                           *paths["logs"].split(", ")))
