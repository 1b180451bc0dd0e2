"""What the other process waits on goes out first: the sim sends each frame before it logs the
truth of it, and the autopilot answers a frame before its telemetry, its other callbacks and
the handling of the rest of the datagram."""

from __future__ import annotations

import socket
import threading

from pymavlink.dialects.v20 import common as mav

from autopilot.link.sim_link import SimLink
from autopilot.loop import Autopilot, load_values
from sim.hil import HilCodec
from sim.model import load_config
from sim.server import SimServer
from sim.simulator import Simulator
from tests.helpers.transport import Recorder


class Logged:
    """The server's socket, with each datagram sent noted in `events`."""

    def __init__(self, sock: socket.socket, sim: Simulator, events: list) -> None:
        self.sock, self.sim, self.events = sock, sim, events

    def sendto(self, data: bytes, addr) -> int:
        self.events.append(("sent", self.sim.time_usec))
        return self.sock.sendto(data, addr)

    def recv(self, n: int, flags: int = 0) -> bytes:
        return self.sock.recv(n, flags)

    def getsockname(self):
        return self.sock.getsockname()

    def close(self) -> None:
        self.sock.close()


def responder(sock: socket.socket, stop: threading.Event) -> None:
    """A lockstep autopilot: each frame answered with its own time, motors stopped."""
    parser = mav.MAVLink(None, 1, 1)
    parser.robust_parsing = True
    sock.settimeout(0.05)
    while not stop.is_set():
        try:
            data, addr = sock.recvfrom(65535)
        except TimeoutError:
            continue
        for m in parser.parse_buffer(data) or []:
            if m.get_type() == "HIL_SENSOR":
                sock.sendto(mav.MAVLink_hil_actuator_controls_message(
                    m.time_usec, [0.0] * 16, 0, 0).pack(parser), addr)


def test_the_sim_logs_a_frame_after_sending_it():
    ap = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    ap.bind(("127.0.0.1", 0))
    stop = threading.Event()
    thread = threading.Thread(target=responder, args=(ap, stop), daemon=True)
    thread.start()
    sim = Simulator(load_config(), seed=1)
    server = SimServer(sim, ap.getsockname(), speedup=0.0)
    events: list[tuple[str, int]] = []
    server.sock = Logged(server.sock, sim, events)  # type: ignore[assignment]
    server.on_step = lambda s, _armed: events.append(("logged", s.time_usec))
    try:
        server.run(duration_s=0.05)
    finally:
        stop.set()
        thread.join()
        server.close()
        ap.close()
    logged = [t for kind, t in events if kind == "logged"]
    assert len(logged) == 19 and server.stats.resends == 0
    for t in logged:  # each frame's truth is logged after the frame went out, before the next
        k = events.index(("logged", t))
        assert events[k - 1] == ("sent", t), events[k - 3:k + 1]


def test_the_autopilot_answers_before_its_callbacks_and_the_rest_of_the_datagram():
    ap = Autopilot(load_values())
    sink = Recorder()
    link = SimLink(ap, sock=sink)
    seen: list[tuple[int, int]] = []
    link.after_tick.append(lambda _out: seen.append((len(sink.sent), link.stats.gps)))
    sim = Simulator(load_config(), seed=1)
    sim.step([0.0] * 8, False)
    codec = HilCodec()
    with_gps = 0
    for _ in range(200):
        out = sim.output
        data = codec.frame(out)
        sent, gps = len(sink.sent), link.stats.gps
        link.handle(data, ("127.0.0.1", 9))
        assert seen[-1] == (sent + 1, gps)  # answered; the fix in the datagram not yet taken
        if out.gps is not None:
            with_gps += 1
            assert link.stats.gps == gps + 1  # taken once the answer is out
        sim.step([0.0] * 8, False)
    assert with_gps >= 4 and link.stats.frames == 200
