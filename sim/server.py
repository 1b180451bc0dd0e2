"""The sim's UDP shell: lockstep with the autopilot, pacing to the wall clock, resend on loss.

Lockstep (default): the sim sends the frame for time t_k and advances to t_{k+1} only after a
HIL_ACTUATOR_CONTROLS reply for that frame arrives. A reply counts for the current frame if
its time_usec equals the frame's, is 0 (unstamped), or matches none of the recent frames (an
autopilot on its own clock); one carrying an older frame's time is stale and ignored. With no
reply within `resend_s` of wall time the same frame is sent again: a lost datagram never
deadlocks.
`speedup` S > 0 keeps sim time at most S times wall time; 0 runs as fast as replies come.
`idle_speedup` I > 0 paces at I (or S, if slower) while the autopilot's replies say disarmed:
a lockstep sim waiting on the pad for a ground station need not burn a CPU. The frames are the
same whatever the pace; only their wall timing changes.
Without lockstep the sim steps on the wall clock with the latest commands it has.
"""

from __future__ import annotations

import errno
import math
import socket
import struct
import sys
import time
from collections import deque
from collections.abc import Callable
from dataclasses import asdict, dataclass

from sim.hil import HilCodec
from sim.simulator import Simulator

GONE_S = 5.0  # --stop-on-disarm: an autopilot that armed and is then silent this long (wall s)


@dataclass
class LinkStats:
    """Counters of one run, printed at exit."""

    frames: int = 0
    resends: int = 0
    stale_replies: int = 0
    late_frames: int = 0
    datagrams_in: int = 0
    send_errors: int = 0
    wall_s: float = 0.0  # wall time spent in run()


class SimServer:
    """Runs a Simulator against one autopilot over UDP."""

    def __init__(self, sim: Simulator, autopilot: tuple[str, int],
                 bind: tuple[str, int] = ("127.0.0.1", 0), speedup: float = 1.0,
                 lockstep: bool = True, resend_s: float = 0.1, idle_speedup: float = 0.0
                 ) -> None:
        for name, x in (("speedup", speedup), ("idle speedup", idle_speedup)):
            if not math.isfinite(x) or x < 0:
                raise ValueError(f"{name} must be a finite number >= 0, got {x}")
        if not lockstep and speedup <= 0:
            raise ValueError("without lockstep the sim needs a wall-clock pace (speedup > 0)")
        if not (math.isfinite(resend_s) and 0.001 <= resend_s <= 60.0):
            raise ValueError(f"resend must be between 0.001 and 60 s, got {resend_s}")
        self.sim = sim
        self.autopilot = _resolve_ipv4(autopilot)
        self.speedup = speedup
        self.idle_speedup = idle_speedup
        self.lockstep = lockstep
        self.resend_s = resend_s
        self.codec = HilCodec()
        self.stats = LinkStats()
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(_resolve_ipv4(bind))
        # blocking reads that time out in the kernel: one syscall per datagram in lockstep;
        # at most 0.1 s so that a stop request is seen promptly whatever resend_s is
        wait_s = min(resend_s, 0.1)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVTIMEO,
                             struct.pack("ll", 0, int(wait_s * 1e6)))
        self._controls: tuple[float, ...] = (0.0,) * len(sim.model.rotors)
        self._armed = False
        self._recent: deque[int] = deque(maxlen=16)
        self._stop = False
        self._last_reply = time.monotonic()
        self._warned = False
        # told of each frame after its datagram is sent (e.g. a truth log): while the
        # autopilot works on it
        self.on_step: Callable[[Simulator, bool], None] | None = None
        self.stop_on_disarm_s: float | None = None  # stop once disarmed this long after arming
        self._was_armed = False
        self._disarmed_at: float | None = None

    @property
    def address(self) -> tuple[str, int]:
        return self.sock.getsockname()

    def stop(self) -> None:
        self._stop = True

    def close(self) -> None:
        self.sock.close()

    def _send(self, datagram: bytes) -> None:
        try:
            self.sock.sendto(datagram, self.autopilot)
        except OSError:
            self.stats.send_errors += 1

    def _receive(self, frame_usec: int, wait: bool) -> bool | None:
        """Read one datagram (waiting up to resend_s if `wait`); None if there was none.

        True if it held a reply for the current frame (its commands are then taken). Free-running
        (no wait) takes every reply: the latest commands are the ones to fly.
        """
        try:
            data = self.sock.recv(65535, 0 if wait else socket.MSG_DONTWAIT)
        except (BlockingIOError, InterruptedError, TimeoutError):
            return None
        except OSError as exc:  # ICMP port unreachable before the autopilot is up
            if exc.errno in (errno.ECONNREFUSED, errno.EHOSTUNREACH, errno.ENETUNREACH):
                return False
            raise
        self.stats.datagrams_in += 1
        got = False
        for reply in self.codec.decode(data):
            t = reply.time_usec
            if wait and t != frame_usec and t != 0 and t in self._recent:
                self.stats.stale_replies += 1
                continue
            self._controls, self._armed = reply.controls, reply.armed
            got = True
        if got:
            self._last_reply = time.monotonic()
            if self._warned:
                log("hauv-sim: the autopilot answers again")
                self._warned = False
        return got

    def run(self, duration_s: float | None = None,
            should_stop: Callable[[], bool] | None = None) -> LinkStats:
        """Run until duration_s of sim time, stop(), or should_stop() returns True."""
        t0 = time.monotonic()
        try:
            return self._run(duration_s, should_stop)
        finally:
            self.stats.wall_s += time.monotonic() - t0

    def _run(self, duration_s: float | None,
             should_stop: Callable[[], bool] | None) -> LinkStats:
        sim, stats = self.sim, self.stats
        if sim.frame == 0:
            # report after one physics step (motors stopped): no frame is stamped 0, which PX4
            # reads as "no time" and which here means an unstamped reply
            sim.step(self._controls, False)
        wall0 = time.monotonic()
        sim_t0 = sim.time_s
        paced_at = self._pace()
        self._last_reply = wall0
        frame_of, send, receive = self.codec.frame, self._send, self._receive
        monotonic, recent, lockstep = time.monotonic, self._recent, self.lockstep
        frame = frame_of(sim.output)
        send(frame)
        sent_at = monotonic()
        while not self._stop and not (should_stop and should_stop()):
            if duration_s is not None and sim.time_s >= duration_s - 1e-9:
                break
            usec = sim.time_usec
            if lockstep:
                if not receive(usec, wait=True):
                    if monotonic() - sent_at >= self.resend_s:
                        send(frame)
                        stats.resends += 1
                        sent_at = monotonic()
                        if not self._warned and sent_at - self._last_reply >= 2.0:
                            host, port = self.autopilot
                            log(f"hauv-sim: no HIL_ACTUATOR_CONTROLS for 2 s: waiting for the "
                                f"autopilot at {host}:{port}")
                            self._warned = True
                        if self.stop_on_disarm_s is not None and self._was_armed and \
                                sent_at - self._last_reply >= GONE_S:
                            log(f"hauv-sim: the autopilot, having armed, has been silent "
                                f"{GONE_S:g} s: the run is over (--stop-on-disarm)")
                            break
                    continue
            else:
                while receive(-1, wait=False) is not None:
                    pass
            recent.append(usec)
            sim.step(self._controls, self._armed)
            stats.frames += 1
            if self.stop_on_disarm_s is not None and self._disarm_done():
                if self.on_step is not None:
                    self.on_step(sim, self._armed)
                break
            pace = self._pace()
            if pace != paced_at:  # armed or disarmed: the new pace counts from here
                paced_at, wall0, sim_t0 = pace, monotonic(), sim.time_s
            if pace > 0:
                target = wall0 + (sim.time_s - sim_t0) / pace
                lag = target - monotonic()
                if lag > 0:
                    time.sleep(lag)
                elif lag < -sim.dt_s and pace == self.speedup:
                    stats.late_frames += 1
                if lag < -0.5:  # far behind (suspended?): re-anchor instead of bursting
                    wall0 -= lag
            frame = frame_of(sim.output)
            send(frame)
            sent_at = monotonic()
            on_step = self.on_step
            if on_step is not None:
                on_step(sim, self._armed)
        return stats

    def _pace(self) -> float:
        """Sim seconds per wall second now (0: as fast as replies come)."""
        idle = self.idle_speedup
        if self._armed or idle <= 0.0 or 0.0 < self.speedup <= idle:
            return self.speedup
        return idle

    def _disarm_done(self) -> bool:
        if self._armed:
            self._was_armed, self._disarmed_at = True, None
            return False
        if not self._was_armed:
            return False
        if self._disarmed_at is None:
            self._disarmed_at = self.sim.time_s
        return self.sim.time_s - self._disarmed_at >= self.stop_on_disarm_s  # type: ignore

    def counters(self) -> dict[str, float]:
        """The run's counters (the link's and the codec's) and where the sim ended, by name."""
        c = self.codec
        n, e, d = self.sim.state[:3]
        return {**asdict(self.stats), "bad_datagrams": c.bad_datagrams,
                "bad_messages": c.bad_messages, "invalid_controls": c.invalid_controls,
                "t_s": self.sim.time_s, "n_m": n, "e_m": e, "up_m": -d}

    def summary(self) -> str:
        s, c = self.stats, self.codec
        n, e, d = self.sim.state[:3]
        return (f"hauv-sim: t={self.sim.time_s:.3f} s at N,E,U={n:.3f},{e:.3f},{-d:.3f} m "
                f"frames={s.frames} resends={s.resends} "
                f"stale={s.stale_replies} late={s.late_frames} in={s.datagrams_in} "
                f"bad_datagrams={c.bad_datagrams} bad_messages={c.bad_messages} "
                f"invalid_controls={c.invalid_controls} send_errors={s.send_errors} "
                f"wall={s.wall_s:.3f}")


def _resolve_ipv4(addr: tuple[str, int]) -> tuple[str, int]:
    """(host, port) with the host resolved once to an IPv4 address; ValueError if it can't be."""
    host, port = addr
    try:
        infos = socket.getaddrinfo(host, port, socket.AF_INET, socket.SOCK_DGRAM)
    except (socket.gaierror, UnicodeError):
        raise ValueError(f"{host}:{port} is not an IPv4 address or a known host name") from None
    return infos[0][4][0], port


def log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)
