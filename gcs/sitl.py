"""hauv-sitl: the whole SITL in one command (a first version; issue 5 completes it).

`hauv-sitl --demo` flies the paper's five-stage mission (missions/naviator.yaml) headless and
as fast as lockstep allows. It starts hauv-autopilot and hauv-sim as separate processes on free
loopback ports and records the ground-station traffic as a tlog (readable by pymavlink's
mavlogdump.py). When the mission ends with the landing, it writes the sim's truth log and a
PNG like the paper's Figs 6-7, prints a summary and the paths, and exits 0. Ctrl-C or SIGTERM
ends both children.
"""

from __future__ import annotations

import argparse
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import missions


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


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
        self.mav.robust_parsing = True
        self.file = path.open("wb")
        self.messages = 0

    def poll(self, timeout_s: float) -> None:
        """Record what arrives within timeout_s."""
        import select
        import struct
        end = time.monotonic() + timeout_s
        while (left := end - time.monotonic()) > 0:
            if not select.select([self.sock], [], [], left)[0]:
                return
            data = self.sock.recv(65535)
            usec = int(time.time() * 1e6)
            for m in self.mav.parse_buffer(data) or []:
                if m.get_type() != "BAD_DATA":
                    self.file.write(struct.pack(">Q", usec) + m.get_msgbuf())
                    self.messages += 1

    def close(self) -> None:
        self.file.close()
        self.sock.close()


def summary(truth_csv: Path) -> str:
    from sim.truthlog import crossings, read
    log = read(truth_csv)
    t, up = log["t_s"], log["up_m"]
    nose = [-p for p in log["pitch_deg"]]
    spans = crossings(log)
    under = [k for k, u in enumerate(up) if u < 0.0]
    cruise = [k for k, p in enumerate(nose) if p >= 65.0]
    lines = [f"flight: {t[-1]:.1f} s of sim time; crossings: "
             + (", ".join(f"{b - a:.2f} s at {a:.1f} s" for a, b in spans) or "none")]
    if under:
        lines.append(f"under water {len(under) * (t[1] - t[0]):.1f} s, deepest "
                     f"{-min(up):.2f} m")
    if cruise:
        k0, k1 = cruise[0], cruise[-1]
        dist = abs(log["n_m"][k1] - log["n_m"][k0]) + abs(log["e_m"][k1] - log["e_m"][k0])
        speed = dist / max(1e-9, t[k1] - t[k0])
        lines.append(f"horizontal mode: pitch {min(nose[k0:k1 + 1]):.1f}-"
                     f"{max(nose[k0:k1 + 1]):.1f} deg for {t[k1] - t[k0]:.1f} s, "
                     f"{speed:.2f} m/s")
    lines.append(f"end: N,E,U = {log['n_m'][-1]:.2f}, {log['e_m'][-1]:.2f}, {up[-1]:.3f} m")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="hauv-sitl", description=__doc__.splitlines()[0])
    ap.add_argument("--demo", action="store_true",
                    help="fly the paper's five-stage mission and write the log, plot, summary")
    ap.add_argument("--log-dir", default="hauv-logs", metavar="DIR",
                    help="where the tlog, truth log and plot go (default ./hauv-logs)")
    ap.add_argument("--seed", type=int, default=0, metavar="N", help="the sim's noise seed")
    ap.add_argument("--timeout", type=float, default=600.0, metavar="S",
                    help="give up after this many seconds of wall time")
    args = ap.parse_args(argv)
    if not args.demo:
        ap.error("only --demo is there yet (issue 5 adds the rest)")

    out = Path(args.log_dir)
    out.mkdir(parents=True, exist_ok=True)
    stamp = time.strftime("%Y%m%d-%H%M%S")
    tlog, truth, png = (out / f"demo-{stamp}.tlog", out / f"demo-{stamp}-truth.csv",
                        out / f"demo-{stamp}.png")
    ap_log, sim_log = out / f"demo-{stamp}-autopilot.log", out / f"demo-{stamp}-sim.log"
    sim_port = free_port()
    gcs = TlogRecorder(tlog)
    gcs_port = gcs.port
    children: list[subprocess.Popen] = []

    def stop(*_: object) -> None:
        for p in children:
            if p.poll() is None:
                os.kill(p.pid, signal.SIGTERM)

    signal.signal(signal.SIGTERM, lambda *a: (stop(), sys.exit(130)))
    try:
        children.append(subprocess.Popen(
            [sys.executable, "-m", "autopilot.cli", "--sim", f"udpin:127.0.0.1:{sim_port}",
             "--out", f"udp:127.0.0.1:{gcs_port}", "--mission",
             str(missions.path("naviator")), "--auto"], stderr=ap_log.open("w")))
        time.sleep(0.5)
        if children[0].poll() is not None:
            print(f"hauv-sitl: hauv-autopilot ended at start: {ap_log.read_text()}",
                  file=sys.stderr)
            return 1
        children.append(subprocess.Popen(
            [sys.executable, "-m", "sim.cli", "--autopilot", f"127.0.0.1:{sim_port}",
             "--speedup", "0", "--seed", str(args.seed), "--log", str(truth),
             "--stop-on-disarm", "1", "--duration", "300"], stderr=sim_log.open("w")))
        end = time.monotonic() + args.timeout
        while children[1].poll() is None and time.monotonic() < end:
            gcs.poll(0.2)
            if children[0].poll() is not None:
                print(f"hauv-sitl: hauv-autopilot died during the flight; see {ap_log}",
                      file=sys.stderr)
                return 1
        if children[1].poll() is None:
            print(f"hauv-sitl: no landing within {args.timeout:.0f} s", file=sys.stderr)
            return 1
    except KeyboardInterrupt:
        print("hauv-sitl: interrupted; stopping both processes", file=sys.stderr)
        return 130
    finally:
        stop()
        for p in children:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                os.kill(p.pid, signal.SIGKILL)
        gcs.close()
    if children[1].returncode != 0:
        print(f"hauv-sitl: hauv-sim failed; see {sim_log}", file=sys.stderr)
        return 1
    done = [line for line in ap_log.read_text().splitlines() if "mission=" in line]
    progress = done[-1].split("mission=")[1] if done else "?"
    print(summary(truth))
    print(f"mission: {progress} items" + ("" if "Landed" in ap_log.read_text() else
                                          " (no landing)"))
    try:
        from sim.plot import plot
        from sim.truthlog import read
        plot(read(truth), png, "missions/naviator.yaml: the paper's five stages")
    except ImportError:
        png = None  # type: ignore[assignment]
        print('hauv-sitl: no plot without matplotlib: pip install -e ".[plot]"',
              file=sys.stderr)
    print(f"tlog:  {tlog}\ntruth: {truth}\nlogs:  {ap_log}, {sim_log}"
          + (f"\nplot:  {png}" if png else ""))
    total = progress.split("/")
    ok = len(total) == 2 and total[0] == total[1] and "Landed" in ap_log.read_text()
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
