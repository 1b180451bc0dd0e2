"""The two SITL processes, started and ended together: hauv-autopilot, then hauv-sim, on
matching loopback ports, each writing its own log, plus a tlog of the ground-station traffic.

Ports for instance N are hauv.ports' plan (as PX4 and ArduPilot SITL number them). The tlog
recorder is one more output on a free port. Children are ended by PID: SIGTERM, then SIGKILL
after a grace period. Each child's CPU time is read from /proc while it runs and just before
it is reaped (Sitl.cpu_s).
"""

from __future__ import annotations

import os
import random
import select
import signal
import socket
import struct
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

from hauv.ports import Ports

READY_TIMEOUT_S = 15.0  # the autopilot's first heartbeat comes within this (imports included)
GRACE_S = 10.0


class LaunchError(RuntimeError):
    """A child that could not start or died; the message names it and its log."""


class TlogRecorder:
    """A ground-station socket that writes every MAVLink message it receives to a tlog: each
    message prefixed by its arrival time, microseconds since 1970 as a big-endian uint64 (the
    format pymavlink's mavlogdump.py and MAVProxy read)."""

    def __init__(self, path: Path) -> None:
        from pymavlink.dialects.v20 import development as mav
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.port = self.sock.getsockname()[1]
        self.mav = mav.MAVLink(None, 255, 190)
        self.no_autopilot = mav.MAV_AUTOPILOT_INVALID
        self.mav.robust_parsing = True
        self.file = path.open("wb")
        self.messages = 0
        self.autopilot_heard = False  # a HEARTBEAT from an autopilot's component has arrived

    def poll(self, timeout_s: float) -> None:
        """Record what arrives within timeout_s (0: what is waiting now)."""
        end = time.monotonic() + timeout_s
        for _ in range(100_000):  # bounded even under a flood
            left = max(0.0, end - time.monotonic())
            if not select.select([self.sock], [], [], left)[0]:
                self.file.flush()  # readable while it runs (`hauv-gcs log summary` of a live one)
                return
            data = self.sock.recv(65535)
            usec = int(time.time() * 1e6)
            for m in self.mav.parse_buffer(data) or []:
                if m.get_type() != "BAD_DATA":
                    self.file.write(struct.pack(">Q", usec) + m.get_msgbuf())
                    self.messages += 1
                    if m.get_type() == "HEARTBEAT" and m.autopilot != self.no_autopilot:
                        self.autopilot_heard = True

    def close(self) -> None:
        self.file.close()
        self.sock.close()


@dataclass
class Options:
    """What both processes are started with (paths may be None: not used)."""

    log_dir: Path
    name: str  # the logs' common prefix
    instance: int = 0
    speedup: float = 1.0
    idle_speedup: float = 0.0  # the sim's pace while disarmed (0: as speedup)
    seed: int = 0
    outs: list[str] = field(default_factory=list)
    state_dir: str | None = None
    signing_key: str | None = None  # the autopilot's --signing-key FILE
    params: str | None = None
    world: str | None = None
    vehicle: str | None = None  # a shipped vehicle or a vehicle file, for both (None: the default)
    mission: str | None = None
    auto: bool = False
    stop_on_disarm_s: float | None = None
    duration_s: float | None = None
    sim_port: int | None = None  # None: 4560 + 10N; a headless run takes a free one
    cpu: int | None = None  # pin both processes to this CPU (the benchmark's arrangement)
    default_outs: bool = True  # also send to the instance's GCS and API ports (else: outs only)
    sysid: int | None = None  # the autopilot's MAVLink system id (None: instance + 1)
    identity: str | None = None  # the autopilot's --identity (None: as its parameters say)


def claim_name(log_dir: Path, name: str) -> str:
    """The logs' prefix of a run of its own: the first of NAME, NAME-2, ... whose tlog this
    process creates (exclusively, so two runs started in the same second never share a log)."""
    for k in range(1, 1000):
        n = name if k == 1 else f"{name}-{k}"
        try:
            (log_dir / f"{n}.tlog").open("x").close()
            return n
        except FileExistsError:
            continue
    raise LaunchError(f"{log_dir}: no free log name for {name}")


class Sitl:
    """Both processes of one SITL vehicle. Use as a context manager: the children end with it."""

    def __init__(self, opt: Options) -> None:
        self.opt = opt
        self.ports = Ports(opt.instance)
        self.sim_port = opt.sim_port or self.ports.sim
        self._name(opt.name)
        self.recorder: TlogRecorder | None = None
        self.autopilot: subprocess.Popen | None = None
        self.sim: subprocess.Popen | None = None
        self._cpu_s: dict[str, float] = {}  # each child's last CPU reading

    def __enter__(self) -> Sitl:
        try:
            self.start()
        except BaseException:
            self.stop()
            raise
        return self

    def __exit__(self, *_: object) -> None:
        self.stop()

    def _name(self, n: str) -> None:
        d = self.opt.log_dir
        self.tlog, self.truth = d / f"{n}.tlog", d / f"{n}-truth.csv"
        self.ap_log, self.sim_log = d / f"{n}-autopilot.log", d / f"{n}-sim.log"

    def _claim(self) -> None:
        self._name(claim_name(self.opt.log_dir, self.opt.name))

    def start(self) -> None:
        o = self.opt
        o.log_dir.mkdir(parents=True, exist_ok=True)
        self._claim()
        self.recorder = TlogRecorder(self.tlog)
        parent = ["--parent", str(os.getpid())]  # the children end with this process
        cmd = [sys.executable, "-m", "autopilot.cli", "--instance", str(o.instance),
               "--sim", f"udpin:127.0.0.1:{self.sim_port}", "--log-out",
               f"udp:127.0.0.1:{self.recorder.port}", *parent]  # the tlog: both directions
        if not o.default_outs:
            cmd.append("--no-default-outs")
        if o.sysid is not None:
            cmd += ["--sysid", str(o.sysid)]
        if o.identity is not None:
            cmd += ["--identity", o.identity]
        for url in o.outs:
            cmd += ["--out", url]
        for flag, value in (("--state-dir", o.state_dir), ("--params", o.params),
                            ("--mission", o.mission), ("--world", o.world),
                            ("--vehicle", o.vehicle), ("--signing-key", o.signing_key)):
            if value is not None:
                cmd += [flag, str(value)]
        if o.auto:
            cmd.append("--auto")
        self.autopilot = subprocess.Popen(cmd, stderr=self.ap_log.open("w"),
                                          stdout=subprocess.DEVNULL)
        self._wait_ready()
        cmd = [sys.executable, "-m", "sim.cli", "--autopilot", f"127.0.0.1:{self.sim_port}",
               "--speedup", f"{o.speedup:g}", "--seed", str(o.seed), "--log", str(self.truth),
               "--truth-rate", "0", "--idle-speedup", f"{o.idle_speedup:g}",
               *parent]  # it flies on its sensors: no truth to send it
        for flag, value in (("--world", o.world), ("--vehicle", o.vehicle),
                            ("--stop-on-disarm", o.stop_on_disarm_s), ("--duration", o.duration_s)):
            if value is not None:
                cmd += [flag, str(value)]
        self.sim = subprocess.Popen(cmd, stderr=self.sim_log.open("w"), stdout=subprocess.DEVNULL)
        if o.cpu is not None and hasattr(os, "sched_setaffinity"):
            for p in (self.autopilot, self.sim):
                os.sched_setaffinity(p.pid, {o.cpu})

    def _wait_ready(self) -> None:
        """Until the autopilot's first heartbeat reaches the tlog recorder: it sends one as soon
        as both its sockets are bound, so the sim may start. LaunchError if it exits first."""
        assert self.autopilot is not None and self.recorder is not None
        end = time.monotonic() + READY_TIMEOUT_S
        while time.monotonic() < end:
            self.recorder.poll(0.05)
            if self.recorder.autopilot_heard:
                return
            if self.autopilot.poll() is not None:
                raise LaunchError("hauv-autopilot did not start: "
                                  f"{last_line(self.ap_log.read_text())}")
        raise LaunchError(f"hauv-autopilot did not start within {READY_TIMEOUT_S:.0f} s; "
                          f"see {self.ap_log}")

    def cpu_s(self) -> dict[str, float]:
        """User + system CPU seconds so far of each child, "autopilot" and "sim", all its threads:
        read now while it is not reaped, else as last read (just before this Sitl reaped it);
        a child never read (not Linux, never started) is absent."""
        self._note_cpu()
        return dict(self._cpu_s)

    def _note_cpu(self) -> None:
        for name, p in (("autopilot", self.autopilot), ("sim", self.sim)):
            if p is not None and p.returncode is None:  # not reaped: its pid is still its own
                s = proc_cpu_s(p.pid)
                if s is not None:
                    self._cpu_s[name] = s

    def check(self) -> None:
        """LaunchError if a child has died; the sim ending by itself (duration, disarm) is not
        a death when it exited 0."""
        assert self.autopilot is not None and self.sim is not None
        self._note_cpu()  # before a poll reaps one
        if self.autopilot.poll() is not None:
            raise LaunchError(f"hauv-autopilot ended (exit {self.autopilot.returncode}): "
                              f"{last_line(self.ap_log.read_text())}; see {self.ap_log}")
        if self.sim.poll() not in (None, 0):
            raise LaunchError(f"hauv-sim ended (exit {self.sim.returncode}): "
                              f"{last_line(self.sim_log.read_text())}; see {self.sim_log}")

    @property
    def sim_done(self) -> bool:
        self._note_cpu()
        return self.sim is not None and self.sim.poll() == 0

    def run_for(self, seconds: float) -> None:
        """Record the tlog for `seconds` of wall time."""
        assert self.recorder is not None
        self.recorder.poll(seconds)

    def stop(self) -> None:
        """End the children by PID (SIGTERM, then SIGKILL after GRACE_S) and close the tlog."""
        children = [p for p in (self.sim, self.autopilot) if p is not None]
        self._note_cpu()
        for p in children:
            if p.poll() is None:
                os.kill(p.pid, signal.SIGTERM)
        for p in children:
            try:
                p.wait(timeout=GRACE_S)
            except subprocess.TimeoutExpired:
                os.kill(p.pid, signal.SIGKILL)
                p.wait(timeout=GRACE_S)
        if self.recorder is not None:
            self.recorder.poll(0.0)  # what the autopilot sent before it ended: its last words
            self.recorder.close()
            self.recorder = None


def proc_cpu_s(pid: int) -> float | None:
    """User + system CPU seconds of process pid so far, all its threads (Linux /proc/PID/stat;
    an ended child not yet reaped: its totals); None where it cannot be read."""
    try:
        with open(f"/proc/{pid}/stat", encoding="ascii", errors="replace") as f:
            return stat_cpu_s(f.read(), os.sysconf("SC_CLK_TCK"))
    except (OSError, ValueError, IndexError):
        return None


def stat_cpu_s(line: str, ticks_per_s: int) -> float:
    """utime + stime of a /proc/PID/stat line, in seconds: fields 14 and 15, counted after the
    command name's last ')' (the name, field 2, may hold spaces and parentheses)."""
    fields = line.rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / ticks_per_s


def last_line(text: str) -> str:
    lines = [x for x in text.strip().splitlines() if x.strip()]
    return lines[-1] if lines else "(no output)"


PICK_LO = 20000  # free ports are drawn from here up to the kernel's ephemeral range


def _ephemeral_lo() -> int:
    """The first port of the kernel's ephemeral range (Linux; 32768 where it cannot be read)."""
    try:
        return int(Path("/proc/sys/net/ipv4/ip_local_port_range").read_text().split()[0])
    except (OSError, ValueError, IndexError):
        return 32768


_PICKED: set[int] = set()


def free_udp_port() -> int:
    """A loopback UDP port free now, below the kernel's ephemeral range and above the
    instances' plan, not handed out before by this process. Below the ephemeral range, so
    that no socket the kernel numbers itself (any socket that sends without binding) takes it
    before the process it is meant for binds it; a port the kernel picked (bind to 0) was
    taken so once, while an autopilot started."""
    return _free_port(socket.SOCK_DGRAM)


def free_tcp_port() -> int:
    """The same for TCP (a server another process starts: a Dask scheduler, mavsdk_server):
    every outgoing connection takes an ephemeral port."""
    return _free_port(socket.SOCK_STREAM)


def _free_port(kind: int) -> int:
    hi = max(PICK_LO + 1000, _ephemeral_lo())
    rng = random.Random(os.getpid() ^ time.monotonic_ns())
    for _ in range(200):
        port = rng.randrange(PICK_LO, hi)
        if port in _PICKED:
            continue
        with socket.socket(socket.AF_INET, kind) as s:
            try:
                s.bind(("127.0.0.1", port))
            except OSError:
                continue
        _PICKED.add(port)
        return port
    with socket.socket(socket.AF_INET, kind) as s:  # a crowded range: the kernel's pick
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]
