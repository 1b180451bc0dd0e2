"""hauv-autopilot: the autopilot process (`hauv-autopilot --help`)."""

from __future__ import annotations

import argparse
import math
import signal
import sys

from params import ParamError


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="hauv-autopilot",
        description="The hybrid air-water autopilot on PX4's HIL link. This build flies one "
                    "behaviour: after boot it holds --height above the surface (negative: a "
                    "depth), level, at the boot heading; modes, missions and ground stations "
                    "come with the next issues.")
    ap.add_argument("--sim", default="udpin:127.0.0.1:4560", metavar="URL",
                    help="where to listen for the simulator (default udpin:127.0.0.1:4560)")
    ap.add_argument("--params", default=None, metavar="FILE",
                    help="YAML overrides of params/autopilot.yaml (or any declared name)")
    ap.add_argument("--ground-truth", action="store_true",
                    help="fly on the simulator's HIL_STATE_QUATERNION instead of the estimator "
                         "(debugging only; run hauv-sim with --truth-rate equal to its --rate)")
    ap.add_argument("--height", type=float, default=None, metavar="M",
                    help="height to hold above the water surface once booted, m (negative is "
                         "a depth; default: stay disarmed)")
    return ap


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(sys.argv[1:] if argv is None else argv)
    import params
    from autopilot.link.sim_link import SimLink, parse_udpin
    from autopilot.loop import Autopilot, load_values

    try:
        if args.height is not None and not math.isfinite(args.height):
            raise ValueError("--height must be finite")
        overrides = params.load_file(args.params) if args.params else None
        ap = Autopilot(load_values(overrides), ground_truth=args.ground_truth)
        ap.height_sp_m = args.height
        link = SimLink(ap, parse_udpin(args.sim))
    except (ParamError, ValueError) as exc:
        print(f"hauv-autopilot: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        print(f"hauv-autopilot: cannot listen on {args.sim}: {exc.strerror}", file=sys.stderr)
        return 2
    signal.signal(signal.SIGTERM, lambda *_: link.stop())
    signal.signal(signal.SIGINT, lambda *_: link.stop())
    print(f"hauv-autopilot: listening for the simulator on {args.sim}", file=sys.stderr,
          flush=True)
    try:
        stats = link.run()
    finally:
        link.close()
    print(f"hauv-autopilot: frames={stats.frames} gps={stats.gps} "
          f"bad_datagrams={stats.bad_datagrams} height={link.last_height_m:.3f} m",
          file=sys.stderr, flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
