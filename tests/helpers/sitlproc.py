"""Test helpers for real processes: `hauv-sitl` on a free instance, and a line-oriented child
(MAVProxy on a pipe) to send commands to and wait for output from. Every child is ended by its
PID, even when the test fails, and every wait has a timeout."""

from __future__ import annotations

import contextlib
import os
import queue
import random
import re
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

from hauv.ports import Ports


def _free(port: int, kind: int = socket.SOCK_DGRAM) -> bool:
    with socket.socket(socket.AF_INET, kind) as s:
        try:
            s.bind(("127.0.0.1", port))
        except OSError:
            return False
    return True


_HANDED_OUT: set[int] = set()
_LEASES: dict[int, int] = {}  # instance -> the fd of its lock file, held while this lives


def _lease(n: int) -> bool:
    """Whether this process now holds instance n against every other test process on this
    machine, another pytest session's too (an flock on a file in the temp folder, which the
    kernel releases when the process ends); True where there is no flock (not POSIX)."""
    try:
        import fcntl
    except ImportError:
        return True
    fd = os.open(Path(tempfile.gettempdir()) / f"hauv-sitl-test-instance-{n}.lock",
                 os.O_CREAT | os.O_RDWR, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        os.close(fd)
        return False
    _LEASES[n] = fd
    return True


def _mine() -> list[int]:
    """The instances this test process may use: 20 to 99 (never a user's first ones),
    shared out between pytest-xdist workers so that two workers never draw the same one."""
    worker = os.environ.get("PYTEST_XDIST_WORKER", "gw0")
    k = int(worker[2:]) if worker[2:].isdigit() else 0
    count = int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1"))
    return [n for n in range(20, 100) if n % count == k % count]


def free_instance() -> int:
    """An instance number whose sim, GCS and API ports are all free now, which this process
    has not handed out before and no other test process holds: a running SITL sends to its
    GCS and API ports without binding them, so a free port alone does not mean that nothing
    sends there, and another pytest session may be about to bind it."""
    mine = _mine()
    for n in random.Random(os.getpid() ^ time.monotonic_ns()).sample(mine, len(mine)):
        if n in _HANDED_OUT or not _lease(n):
            continue
        _HANDED_OUT.add(n)
        p = Ports(n)
        if all(_free(x) for x in (p.sim, p.gcs, p.api)):
            return n
    raise RuntimeError(f"no free SITL instance among {mine}")


def stop(p: subprocess.Popen, grace_s: float = 15.0) -> tuple[int, bool]:
    """SIGTERM, then SIGKILL after grace_s, by PID: (exit code, whether it ended by itself)."""
    if p.poll() is None:
        os.kill(p.pid, signal.SIGTERM)
        try:
            p.wait(timeout=grace_s)
        except subprocess.TimeoutExpired:
            os.kill(p.pid, signal.SIGKILL)
            p.wait(timeout=grace_s)
            return p.returncode, False
    return p.returncode, True


def end(p: subprocess.Popen, grace_s: float = 15.0) -> bool:
    """SIGTERM, then SIGKILL after grace_s, by PID; False if it had to be killed."""
    return stop(p, grace_s)[1]


def exit_code(p: subprocess.Popen, grace_s: float = 10.0) -> int:
    """SIGTERM, then SIGKILL after grace_s, by PID; the exit code."""
    return stop(p, grace_s)[0]


# a lockstep SITL waiting on the pad for a test's ground station runs at most this fast: the
# parameter and mission exchanges take wall time, and sim time need not race through them
IDLE_SPEEDUP = 2.0


class Sitl:
    """`hauv-sitl --instance N` as a process; its children's PIDs come from its banner so
    that they can be ended too if it cannot end them itself. The vehicle is system `sysid`
    (1: the tests' ground stations address system 1), or with None hauv-sitl's default,
    N + 1."""

    def __init__(self, log_dir: Path, *extra: str, speedup: float = 1.0,
                 sysid: int | None = 1, idle_speedup: float = IDLE_SPEEDUP,
                 wait: bool = True) -> None:
        self.instance = free_instance()
        self.ports = Ports(self.instance)
        self.log_dir = log_dir
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "sitl.cli", "--instance", str(self.instance), "--speedup",
             f"{speedup:g}", "--idle-speedup", f"{idle_speedup:g}", "--log-dir", str(log_dir),
             *([] if sysid is None else ["--sysid", str(sysid)]), *extra],
            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        self.lines = Lines(self.proc)
        self.sysid: int | None = None
        self.child_pids: list[int] = []
        if wait:
            self.ready()

    def ready(self) -> Sitl:
        """Until the banner names the system and both children's PIDs (what the constructor
        waits for unless told wait=False, so that several can start at once)."""
        head = self.lines.expect(r"^hauv-sitl: instance \d+ \(system (\d+)\)", 30.0)
        self.sysid = int(head.group(1))  # as the banner says
        m = self.lines.expect(r"pids: hauv-autopilot (\d+), hauv-sim (\d+)", 30.0)
        self.child_pids = [int(m.group(1)), int(m.group(2))]
        return self

    def close(self) -> None:
        if not end(self.proc, 25.0):  # it could not end its children: end them by PID
            for pid in self.child_pids:
                with contextlib.suppress(ProcessLookupError):
                    os.kill(pid, signal.SIGKILL)

    def log(self, which: str) -> str:
        """The autopilot's or the sim's log ('autopilot' or 'sim')."""
        return next(self.log_dir.glob(f"*-{which}.log")).read_text()


class Lines:
    """A child's output, line by line, read on a thread; expect() waits for a pattern."""

    def __init__(self, proc: subprocess.Popen) -> None:
        self.proc = proc
        self.seen: list[str] = []
        self._q: queue.Queue[str | None] = queue.Queue()
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self) -> None:
        assert self.proc.stdout is not None
        for line in self.proc.stdout:
            self._q.put(line.rstrip("\n"))
        self._q.put(None)

    def _lines(self, seconds: float):
        """The lines that arrive within `seconds`, as they come (each also kept in seen)."""
        end_t = time.monotonic() + seconds
        while (left := end_t - time.monotonic()) > 0:
            try:
                line = self._q.get(timeout=left)
            except queue.Empty:
                return
            if line is None:
                return
            self.seen.append(line)
            yield line

    def expect(self, pattern: str, timeout_s: float) -> re.Match:
        """The first new line matching pattern; AssertionError with the output on a timeout."""
        rx = re.compile(pattern)
        for line in self._lines(timeout_s):
            if m := rx.search(line):
                return m
        tail = "\n".join(self.seen[-25:])
        raise AssertionError(f"no line matching {pattern!r} within {timeout_s:g} s; "
                             f"last output:\n{tail}")

    def drain(self, seconds: float) -> list[str]:
        """Every line that arrives within `seconds`."""
        return list(self._lines(seconds))


class Child:
    """A command-line program on a pipe (MAVProxy): send lines, expect output."""

    def __init__(self, cmd: list[str], cwd: Path) -> None:
        self.proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     stderr=subprocess.STDOUT, text=True, cwd=cwd, bufsize=1)
        self.lines = Lines(self.proc)

    def send(self, line: str) -> None:
        assert self.proc.stdin is not None
        self.proc.stdin.write(line + "\n")
        self.proc.stdin.flush()

    def expect(self, pattern: str, timeout_s: float = 10.0) -> re.Match:
        return self.lines.expect(pattern, timeout_s)

    def drain(self, seconds: float) -> list[str]:
        return self.lines.drain(seconds)

    def close(self) -> None:
        """SIGTERM by PID, then a line and the end of its input: MAVProxy's handler only
        flags the stop, which its input loop sees once a line comes. SIGKILL if it is still
        running 10 s on."""
        if self.proc.poll() is None:
            with contextlib.suppress(ProcessLookupError):
                os.kill(self.proc.pid, signal.SIGTERM)
            with contextlib.suppress(OSError, ValueError):
                self.send("")
                self.proc.stdin.close()  # type: ignore[union-attr]
        end(self.proc, 10.0)


def mavproxy(sitl: Sitl, state_dir: Path) -> Child:
    """MAVProxy headless on the SITL's GCS port, its state in state_dir, once it has detected
    the vehicle (the caller ends it)."""
    mp = Child([sys.executable, "-m", "MAVProxy.mavproxy",
                f"--master=udpin:127.0.0.1:{sitl.ports.gcs}", "--nowait",
                f"--state-basedir={state_dir}"], cwd=state_dir)
    try:
        mp.expect(r"Detected vehicle 1:1", 30)
    except BaseException:
        mp.close()
        raise
    return mp


def dive_mission(folder: Path, loiter_s: float = 25.0) -> Path:
    """A mission file in folder: take off, dive to 1 m 2 m north, loiter_s there, surface,
    RTL."""
    path = folder / "dive.yaml"
    path.write_text("mission:\n  - takeoff: {alt: 1.0}\n"
                    "  - waypoint: {north: 2, east: 0, alt: -1.0}\n"
                    f"  - loiter: {{seconds: {loiter_s:g}}}\n"
                    "  - waypoint: {north: 2, east: 0, alt: 1.0}\n  - rtl: {}\n")
    return path
