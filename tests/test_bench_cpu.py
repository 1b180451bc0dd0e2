"""The CPU a frame of hauv-sitl bench's lockstep run (part 2): each child's user + system CPU
seconds from /proc/PID/stat, read by sitl.launcher.Sitl while the child runs and once more just
before it is reaped, divided by the frames of the run."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from sitl.bench.flights import cpu_us_a_frame
from sitl.launcher import Options, Sitl, proc_cpu_s, stat_cpu_s

SPIN = ("import time\nt = time.process_time()\nwhile time.process_time() - t < {s}:\n    pass\n")


def test_a_stat_line_is_read_past_a_command_name_with_spaces_and_parentheses():
    # pid (comm) state ppid pgrp session tty tpgid flags minflt cminflt majflt cmajflt utime stime
    line = "4242 (python3 -m (x) y) R 1 4242 4242 0 -1 4194304 900 0 0 0 250 37 5 1 20 0 1 0\n"
    assert stat_cpu_s(line, 100) == pytest.approx(2.87)
    assert stat_cpu_s(line, 250) == pytest.approx(287 / 250)


def test_cpu_a_frame_is_the_difference_over_the_frames():
    assert cpu_us_a_frame(0.5, 2.5, 10_000) == pytest.approx(200.0)
    assert cpu_us_a_frame(None, 2.5, 10_000) is None
    assert cpu_us_a_frame(0.5, None, 10_000) is None
    assert cpu_us_a_frame(0.5, 2.5, 0) is None


def _zombie(proc: subprocess.Popen, timeout_s: float = 30.0) -> None:
    """Until proc has ended, not reaped (its /proc entry says Z)."""
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        state = Path(f"/proc/{proc.pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
        if state == "Z":
            return
        time.sleep(0.01)
    raise AssertionError("the child did not end")


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs Linux /proc")
def test_a_child_that_ended_keeps_its_whole_cpu_time_after_sitl_reaped_it(tmp_path):
    """The sim ends by itself at the end of a bench flight and sim_done reaps it: what cpu_s
    says afterwards is its total, read from the ended child just before the reaping."""
    sitl = Sitl(Options(tmp_path, "cpu"))
    sitl.autopilot = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    sitl.sim = subprocess.Popen([sys.executable, "-c", SPIN.format(s=0.4)])
    try:
        assert proc_cpu_s(os.getpid()) is not None
        _zombie(sitl.sim)
        assert sitl.sim_done  # reaped here, exit 0
        assert sitl.sim.returncode == 0 and proc_cpu_s(sitl.sim.pid) is None
        cpu = sitl.cpu_s()
        assert 0.35 <= cpu["sim"] < 5.0, cpu
        assert 0.0 <= cpu["autopilot"] < 0.35, cpu  # asleep: read while it runs
    finally:
        for p in (sitl.autopilot, sitl.sim):
            if p.poll() is None:
                p.kill()
            p.wait(timeout=30)
