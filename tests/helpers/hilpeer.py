"""A test autopilot: a UDP peer that receives the sim's frames and answers with actuator commands.

Starts `hauv-sim` as a child process pointed at this peer (a free port picked at run time) and
always ends it by PID, even when the test fails.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from dataclasses import dataclass, field

from pymavlink.dialects.v20 import common as mavlink

ARMED = mavlink.MAV_MODE_FLAG_SAFETY_ARMED


@dataclass
class Frame:
    """The messages of one sim datagram, by type name."""

    msgs: dict[str, list] = field(default_factory=dict)

    def get(self, name: str):
        items = self.msgs.get(name)
        return items[-1] if items else None

    @property
    def time_usec(self) -> int:
        return self.get("HIL_SENSOR").time_usec

    def array(self, array_id: int):
        for m in self.msgs.get("DEBUG_FLOAT_ARRAY", []):
            if m.array_id == array_id:
                return list(m.data)
        return None


class HilPeer:
    """Run hauv-sim against this process over loopback UDP."""

    def __init__(self, *sim_args: str, timeout_s: float = 60.0) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(5.0)
        self.port = self.sock.getsockname()[1]
        self.mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
        self.mav.robust_parsing = True
        self.sim_addr: tuple[str, int] | None = None
        # ground truth every frame: the tests read it as the physics' answer
        cmd = [sys.executable, "-m", "sim.cli", "--autopilot", f"127.0.0.1:{self.port}",
               "--truth-rate", "1000", *sim_args]
        self.proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                     text=True)
        self.deadline = time.monotonic() + timeout_s
        self.stderr = ""

    def __enter__(self) -> HilPeer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> str:
        if self.proc.poll() is None:
            os.kill(self.proc.pid, signal.SIGTERM)
            try:
                _, self.stderr = self.proc.communicate(timeout=10)
            except subprocess.TimeoutExpired:
                os.kill(self.proc.pid, signal.SIGKILL)
                _, self.stderr = self.proc.communicate(timeout=10)
        elif not self.stderr:
            _, self.stderr = self.proc.communicate(timeout=10)
        self.sock.close()
        return self.stderr

    def recv(self, timeout_s: float = 5.0) -> Frame:
        """The next datagram from the sim, parsed."""
        if time.monotonic() > self.deadline:
            raise TimeoutError("test exceeded its overall deadline")
        self.sock.settimeout(timeout_s)
        data, addr = self.sock.recvfrom(65535)
        self.sim_addr = addr
        frame = Frame()
        for m in self.mav.parse_buffer(data) or []:
            frame.msgs.setdefault(m.get_type(), []).append(m)
        return frame

    def send_raw(self, data: bytes) -> None:
        assert self.sim_addr is not None
        self.sock.sendto(data, self.sim_addr)

    def reply(self, frame: Frame, controls: list[float], armed: bool = True,
              time_usec: int | None = None) -> None:
        ctl = list(controls) + [0.0] * (16 - len(controls))
        msg = mavlink.MAVLink_hil_actuator_controls_message(
            frame.time_usec if time_usec is None else time_usec, ctl, ARMED if armed else 0, 0)
        self.send_raw(msg.pack(self.mav))

    def fly(self, controls: list[float], seconds: float, armed: bool = True,
            frame: Frame | None = None) -> list[Frame]:
        """Answer every frame with `controls` for `seconds` of sim time; return the frames."""
        frames = []
        frame = frame or self.recv()
        t_end = frame.time_usec + round(seconds * 1e6)
        while True:
            frames.append(frame)
            if frame.time_usec >= t_end:
                return frames
            self.reply(frame, controls, armed)
            frame = self.recv()


def latest_array(frames: list[Frame], array_id: int) -> list[float]:
    """The newest DEBUG_FLOAT_ARRAY of that id among the frames (the ESC array is decimated)."""
    for f in reversed(frames):
        data = f.array(array_id)
        if data is not None:
            return data
    raise AssertionError(f"no DEBUG_FLOAT_ARRAY {array_id} in {len(frames)} frames")
