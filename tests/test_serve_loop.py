"""The link's event loop (sim_link.serve): in lockstep one read per frame on the sim's socket
(none that finds nothing), idle() on its own wall-clock period rather than after every frame,
and still every IDLE_S while nothing comes."""

import socket
import threading
import time

from autopilot.link.sim_link import IDLE_S, serve

FRAMES = 300


class CountingSocket(socket.socket):
    """A UDP socket that counts its reads, and the reads that found nothing."""

    def __init__(self) -> None:
        super().__init__(socket.AF_INET, socket.SOCK_DGRAM)
        self.reads = 0
        self.empty = 0

    def recvfrom(self, *args):  # type: ignore[override]
        self.reads += 1
        try:
            return super().recvfrom(*args)
        except BlockingIOError:
            self.empty += 1
            raise


def _lockstep(one_each: bool) -> tuple[CountingSocket, int, float]:
    """serve() on one socket against a peer that sends the next datagram only when the last
    is answered: (the socket, idle() calls, wall s)."""
    link, peer = CountingSocket(), socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    idles = [0]
    stop = threading.Event()
    try:
        link.bind(("127.0.0.1", 0))
        peer.bind(("127.0.0.1", 0))
        peer.settimeout(5.0)

        def answer(data: bytes, addr) -> None:
            link.sendto(data, addr)

        def idle() -> None:
            idles[0] += 1

        th = threading.Thread(target=serve, args=([(link, answer)], stop.is_set, idle),
                              kwargs={"one_each": (link,) if one_each else ()})
        th.start()
        try:
            t0 = time.monotonic()
            for k in range(FRAMES):
                peer.sendto(b"%d" % k, link.getsockname())
                assert peer.recv(64) == b"%d" % k
            wall = time.monotonic() - t0
        finally:
            stop.set()
            th.join(timeout=5.0)
        assert not th.is_alive()
        return link, idles[0], wall
    finally:
        link.close()
        peer.close()


def test_a_lockstep_socket_is_read_once_a_frame_and_idle_runs_on_its_period():
    link, idles, wall = _lockstep(one_each=True)
    assert link.empty == 0 and link.reads == FRAMES
    assert 1 <= idles <= wall / IDLE_S + 2 < FRAMES, (idles, wall)


def test_a_batch_socket_reads_until_it_finds_nothing():
    """The other sockets (a ground station's) drain a burst: a read that finds nothing ends
    it (the premise of the test above: it would count them; a peer in another thread may
    have sent the next datagram before that read, so not every frame has one)."""
    link, _, _ = _lockstep(one_each=False)
    assert link.empty > FRAMES // 10 and link.reads == FRAMES + link.empty


def test_idle_runs_while_nothing_comes():
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    times: list[float] = []
    t0 = time.monotonic()
    try:
        serve([(sock, lambda _d, _a: None)], lambda: time.monotonic() - t0 > 0.3,
              lambda: times.append(time.monotonic()), one_each=(sock,))
    finally:
        sock.close()
    assert len(times) >= 5  # 0.3 s at IDLE_S (0.02 s) is 15; a loaded machine stretches it
    assert max(b - a for a, b in zip(times, times[1:], strict=False)) < 0.25
