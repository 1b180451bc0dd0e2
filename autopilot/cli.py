"""hauv-autopilot: the autopilot process (`hauv-autopilot --help`)."""

from __future__ import annotations

import argparse
import math
import signal
import sys

from hauv.lifetime import end_with_parent, orphaned
from hauv.ports import API_BASE, GCS_BASE, HOST, SIM_BASE, STRIDE
from params import ParamError


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="hauv-autopilot",
        description="The hybrid air-water autopilot on PX4's HIL link: air and water modes, "
                    "dives and breaches through the surface with the interface throttle cut, "
                    "missions above and below the surface.")
    ap.add_argument("--sim", default=None, metavar="URL",
                    help=f"where to listen for the simulator (default udpin:{HOST}:{SIM_BASE}, "
                         f"plus {STRIDE} per instance)")
    ap.add_argument("--out", action="append", default=[], metavar="URL",
                    help="also send to this ground station or API, udp:HOST:PORT "
                         f"(repeatable). Always sent to: udp:{HOST}:{GCS_BASE} (GCS) and "
                         f"udp:{HOST}:{API_BASE} (API, as PX4) for instance 0, GCS plus "
                         f"{STRIDE} per instance and the API as hauv/ports.py plans it; "
                         "whoever talks to the GCS port is answered too")
    ap.add_argument("--log-out", default=None, metavar="URL",
                    help="udp:HOST:PORT that gets what --out gets and also a copy of every "
                         "datagram the ground stations send: both directions, for a tlog "
                         "recorder (hauv-sitl's), as MAVProxy's tlog holds both")
    ap.add_argument("--no-default-outs", action="store_true",
                    help="send only to the --out targets, not to the instance's GCS and API "
                         "ports (a headless run: nothing lands on a ground station it did not "
                         "ask for)")
    ap.add_argument("--parent", type=int, default=None, metavar="PID",
                    help="end when process PID (this one's parent) ends: hauv-sitl passes "
                         "its own")
    ap.add_argument("--instance", type=int, default=0, metavar="N",
                    help=f"vehicle N of several: every default port plus {STRIDE}*N "
                         "(ArduPilot's -I)")
    ap.add_argument("--sysid", type=int, default=None, metavar="ID",
                    help="MAVLink system id (default: instance + 1, as PX4's -i N; a "
                         "--params file or a kept set of MAV_SYS_ID overrides it)")
    ap.add_argument("--gcs-bind", default="udpin:127.0.0.1:0", metavar="URL",
                    help="the GCS port to listen on (default: any free loopback port; it is "
                         "printed)")
    ap.add_argument("--state-dir", default=None, metavar="DIR",
                    help="keep the parameters set and the mission accepted from a ground "
                         "station here (DIR/params.yaml, DIR/mission.json, written "
                         "atomically) and start from them")
    ap.add_argument("--signing-key", default=None, metavar="FILE",
                    help="MAVLink 2 signing on the ground-station link: the key is sha256 of "
                         "the passphrase on FILE's first line (as MAVProxy's `signing setup "
                         "PASSPHRASE`); every message out is signed, and unsigned or badly "
                         "signed commands, modes, parameter sets, mission writes and pilot "
                         "input are refused (heartbeats, reads and REQUEST_MESSAGE still "
                         "answered)")
    ap.add_argument("--params", default=None, metavar="FILE",
                    help="YAML overrides of params/autopilot.yaml (or any declared name)")
    ap.add_argument("--world", default=None, metavar="FILE",
                    help="YAML overrides of params/world.yaml (home, water depth, pad, sea), the "
                         "same file as hauv-sim's --world")
    ap.add_argument("--ground-truth", action="store_true",
                    help="fly on the simulator's HIL_STATE_QUATERNION instead of the estimator "
                         "(debugging only; run hauv-sim with --truth-rate equal to its --rate)")
    ap.add_argument("--height", type=float, default=None, metavar="M",
                    help="once booted, arm and fly in GUIDED to this height above the water "
                         "surface, m (negative: a depth, through the surface; default: stay "
                         "disarmed)")
    ap.add_argument("--mission", default=None, metavar="FILE",
                    help="load a mission (YAML or QGC WPL 110, see hauv/missionfile.py)")
    ap.add_argument("--auto", action="store_true",
                    help="with --mission: once booted, arm and fly it in AUTO")
    return ap


class StartUp:
    """What the command line asked for, done on the first tick the pre-arm checks pass (or,
    WAIT_S of sim time after the estimator is ready, refused with the reason); and the
    commander's messages printed as they come."""

    WAIT_S = 20.0

    def __init__(self, ap, height_m: float | None, auto: bool) -> None:
        self.ap, self.height_m, self.auto = ap, height_m, auto
        self.done = height_m is None and not auto
        self._ready_s: float | None = None
        self._ticks = 0
        ap.commander.listeners.append(self.say)

    def __call__(self, _out) -> None:
        c, st = self.ap.commander, self.ap.state
        if not self.done and c.ready and st is not None:
            if self._ready_s is None:
                self._ready_s = st.time_s
            self._ticks += 1
            if self._ticks % 10:  # the checks every 10th frame: they are not free
                return
            if c.prearm_failures() and st.time_s - self._ready_s < self.WAIT_S:
                return
            self.done = True
            if self.auto:
                r = c.start_mission(st)
            else:
                r = c.arm(st)
                if r.ok and self.height_m is not None:
                    r = (c.takeoff(self.height_m, st) if self.height_m > 0.3
                         else c.goto(math.nan, math.nan, self.height_m, st))
            if not r.ok:
                print(f"hauv-autopilot: {r.reason}", file=sys.stderr, flush=True)

    def say(self, text: str, _severity: int = 6) -> None:
        st = self.ap.state
        t = st.time_s if st is not None else 0.0
        print(f"hauv-autopilot: t={t:.2f} {text}", file=sys.stderr, flush=True)


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(sys.argv[1:] if argv is None else argv)
    import params
    from autopilot import paramtable
    from autopilot.link.gcs_link import GcsLink, parse_udp
    from autopilot.link.sim_link import SimLink, parse_udpin
    from autopilot.loop import Autopilot
    from autopilot.statedir import StateDir
    from hauv import missionfile
    from hauv.ports import MAX_INSTANCE, Ports
    from hauv.signing import load_key

    try:
        if args.height is not None and not math.isfinite(args.height):
            raise ValueError("--height must be finite")
        if not 0 <= args.instance <= MAX_INSTANCE:
            raise ValueError(f"--instance must be 0 to {MAX_INSTANCE}")
        ports = Ports(args.instance)
        sim_url = args.sim or f"udpin:{HOST}:{ports.sim}"
        if args.auto and not args.mission:
            raise ValueError("--auto needs --mission FILE")
        key = load_key(args.signing_key) if args.signing_key else None
        if args.sysid is not None and not 1 <= args.sysid <= 250:
            raise ValueError("--sysid must be 1 to 250")
        overrides: dict = {"MAV_SYS_ID": args.instance + 1 if args.sysid is None else args.sysid}
        overrides.update(params.load_file(args.world) if args.world else {})
        overrides.update(params.load_file(args.params) if args.params else {})
        state = StateDir(args.state_dir) if args.state_dir else None
        saved = state.load_params() if state else {}
        ap = Autopilot(paramtable.load(overrides, saved), ground_truth=args.ground_truth)
        if args.mission:
            r = ap.commander.set_mission(missionfile.load(args.mission, ap.commander.site))
            if not r.ok:
                raise ValueError(f"{args.mission}: {r.reason}")
        elif state is not None:
            from autopilot.statedir import StateError
            try:
                kept = state.load_mission(ap.commander.site)
            except StateError as exc:  # damaged: say so and start without it, keeping the file
                print(f"hauv-autopilot: the kept mission is not used: {exc}", file=sys.stderr)
                kept = None
            r = ap.commander.set_mission(kept) if kept is not None else None
            if r is not None and not r.ok:
                print(f"hauv-autopilot: the kept mission is not used: {r.reason}",
                      file=sys.stderr)
            elif kept is not None:
                print(f"hauv-autopilot: mission of {len(kept)} items from {state.mission_file}",
                      file=sys.stderr)
        try:
            link = SimLink(ap, parse_udpin(sim_url))
        except OSError as exc:
            raise ValueError(f"cannot listen for the simulator on {sim_url}: "
                             f"{exc.strerror}") from None
        link.after_tick.append(StartUp(ap, args.height, args.auto))
        log_out = None if args.log_out is None else parse_udp(args.log_out)
        outs = [*([] if args.no_default_outs else [(HOST, ports.gcs), (HOST, ports.api)]),
                *(parse_udp(u) for u in args.out), *([log_out] if log_out else [])]
        try:
            gcs = GcsLink(ap, outs, parse_udpin(args.gcs_bind, any_port=True), state=state,
                          key=key)
        except OSError as exc:
            link.close()
            raise ValueError(f"cannot listen for ground stations on {args.gcs_bind}: "
                             f"{exc.strerror}") from None
        gcs.mirror = log_out
        link.after_tick.append(gcs.after_tick)
    except (ParamError, ValueError) as exc:
        print(f"hauv-autopilot: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        what = f"use {exc.filename}" if exc.filename else "listen (a port in use?)"
        print(f"hauv-autopilot: cannot {what}: {exc.strerror}", file=sys.stderr)
        return 2
    signal.signal(signal.SIGTERM, lambda *_: link.stop())
    signal.signal(signal.SIGINT, lambda *_: link.stop())
    if args.parent is not None:
        end_with_parent(args.parent)

    def idle() -> None:
        gcs.wall()
        if orphaned(args.parent):  # where the kernel does not tell (not Linux)
            link.stop()
    host, port = gcs.address
    print(f"hauv-autopilot: system {gcs.sysid}; listening for the simulator on {sim_url}; "
          "ground stations: "
          f"udp {host}:{port}, sending to "
          f"{', '.join(f'{h}:{p}' for h, p in outs) or 'no one (--no-default-outs)'}"
          + ("; signed (MAVLink 2 signing)" if gcs.signing else ""),
          file=sys.stderr, flush=True)
    try:
        stats = link.run([(gcs.sock, gcs.handle)], idle=idle)
    finally:
        link.close()
        gcs.close()
    c = ap.commander
    refused = f" signing_refused={gcs.signing.refused}" if gcs.signing else ""
    print(f"hauv-autopilot: frames={stats.frames} gps={stats.gps} "
          f"bad_datagrams={stats.bad_datagrams}{refused} height={link.last_height_m:.3f} m "
          f"mode={c.mode.name} armed={int(c.armed)} "
          f"mission={c.mission_seq}/{len(c.mission)}",
          file=sys.stderr, flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
