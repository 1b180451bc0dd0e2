"""`hauv-sitl vehicle show NAME|FILE [--plot PNG]`: a vehicle as both processes will build it.

Prints the resolved rotor table (motor order, hub in body FRD from the CG, thrust axis, spin,
type, layer), the rotor types, the mass and displaced volume, and per medium (each rotor
wholly in it, at its speed limit there) the hover fraction and the largest collective thrust
and roll, pitch and yaw torques. `--plot` draws the layout: a top view (rotor numbers, spin)
and a side view against the surface line as the vehicle stands level with its CG on it.
`hauv-sitl vehicle list` names the shipped vehicles.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import vehicles
from vehicles.authority import authority

SPIN = {-1.0: "ccw", 1.0: "cw"}


def describe(v: vehicles.Vehicle) -> str:
    """The text `vehicle show` prints."""
    val = v.values
    vol_l = 1000.0 * val["mass_kg"] * (val["g_air_m_s2"] - val["g_water_m_s2"]) / (
        val["rho_water_kg_m3"] * val["g_air_m_s2"])
    lines = [f"vehicle {v.name}" + (f": {v.doc}" if v.doc else ""),
             "from " + " <- ".join(v.files),
             f"mass {val['mass_kg']:g} kg, displaced volume {vol_l:.3g} L "
             f"(net weight in water {val['mass_kg'] * val['g_water_m_s2']:.3g} N), "
             f"inertia {val['ixx_kg_m2']:g}, {val['iyy_kg_m2']:g}, {val['izz_kg_m2']:g} kg m^2",
             "",
             f"{'motor':>5} {'x_m':>8} {'y_m':>8} {'z_m':>8}  {'axis (FRD)':<20} {'spin':<4} "
             f"{'type':<10} layer"]
    for r in v.rotors:
        x, y, z = r.pos_frd_m
        axis = "up" if r.axis_frd == (0.0, 0.0, -1.0) else \
            "[" + ", ".join(f"{c:.3g}" for c in r.axis_frd) + "]"
        lines.append(f"{r.number:>5} {x:8.4f} {y:8.4f} {z:8.4f}  {axis:<20} "
                     f"{SPIN[r.spin_z]:<4} {r.type.name:<10} {r.layer or '-'}")
    used = {r.type.name for r in v.rotors}
    lines += ["", f"{'type':<10} {'k_t_m4':>9} {'k_q_m5':>9} {'w_air':>7} {'w_water':>7} "
                  f"{'I_kg_m2':>8} {'I_max_a':>7}  (w: speed limit, rad/s)"]
    for t in v.rotor_types.values():
        if t.name in used:
            lines.append(f"{t.name:<10} {t.k_t_m4:9.3g} {t.k_q_m5:9.3g} "
                         f"{t.omega_max_air_rad_s:7.1f} {t.omega_max_water_rad_s:7.2f} "
                         f"{t.rotor_inertia_kg_m2:8.2g} {t.motor_current_max_a:7.1f}")
    lines += ["", f"{'medium':<6} {'hover':>6} {'thrust_n':>9} {'roll_nm':>8} {'pitch_nm':>8} "
                  f"{'yaw_nm':>8}  (every rotor at its limit there; hover: net weight / thrust)"]
    for medium in ("air", "water"):
        a = authority(v, medium)
        lines.append(f"{medium:<6} {a.hover_fraction:6.3f} {a.thrust_n:9.2f} {a.roll_nm:8.3f} "
                     f"{a.pitch_nm:8.3f} {a.yaw_nm:8.3f}")
    if v.autopilot:
        lines += ["", "autopilot defaults: " + ", ".join(f"{k} {x:g}"
                                                        for k, x in v.autopilot.items())]
    return "\n".join(lines)


def plot(v: vehicles.Vehicle, png: str | Path) -> None:
    """The layout: top view (x forward up the page, y right) and side view (x right, up)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle, FancyArrowPatch

    fig, (top, side) = plt.subplots(1, 2, figsize=(11, 5.2))
    reach = max(max(abs(c) for c in r.pos_frd_m[:2]) + r.type.rotor_radius_m
                for r in v.rotors) * 1.25
    colours = {name: f"C{k}" for k, name in enumerate(v.rotor_types)}
    top.plot([0], [0], "k+", ms=12)
    for r in v.rotors:
        x, y, z = r.pos_frd_m
        c = colours[r.type.name]
        top.plot([0.0, y], [0.0, x], color="0.6", lw=2, zorder=0)
        upper = z <= min(q.pos_frd_m[2] for q in v.rotors if q.pos_frd_m[:2] == (x, y))
        top.add_patch(Circle((y, x), r.type.rotor_radius_m, fill=False, color=c,
                             lw=1.5 if upper else 0.8, ls="-" if upper else "--"))
        # the spin, as an arc arrow on the disc (seen from above: ccw turns left)
        rad = (0.75 if upper else 0.5) * r.type.rotor_radius_m
        sign = 1 if r.spin_z < 0 else -1
        top.add_patch(FancyArrowPatch((y + rad, x), (y, x + sign * rad), color=c,
                                      connectionstyle=f"arc3,rad={0.4 * sign}",
                                      arrowstyle="->", mutation_scale=10))
        disc = max(q.type.rotor_radius_m for q in v.rotors if q.pos_frd_m[:2] == (x, y))
        dy = 0.35 * disc * (1 if upper else -1)
        top.annotate(f"{r.number} {SPIN[r.spin_z]}", (y, x + dy), ha="center", va="center",
                     fontsize=8, color=c)
    top.set(xlim=(-reach, reach), ylim=(-reach, reach), aspect="equal",
            xlabel="body y, right (m)", ylabel="body x, forward (m)",
            title="from above (solid: upper or only rotor on an arm)")
    side.axhline(0.0, color="tab:blue", lw=1.2)
    side.axhspan(-10, 0.0, color="tab:blue", alpha=0.08)
    band = v.values["surface_band_m"]
    side.axhspan(-band, band, color="tab:orange", alpha=0.2, lw=0)
    side.plot([0], [0], "k+", ms=12)
    seen: dict[tuple[float, float], list[int]] = {}  # rotors one behind another
    for r in v.rotors:
        x, _, z = r.pos_frd_m
        c = colours[r.type.name]
        rr = r.type.rotor_radius_m
        side.plot([x - rr, x + rr], [-z, -z], color=c, lw=2.5)
        seen.setdefault((round(x, 6), round(z, 6)), []).append(r.number)
    for (x, z), numbers in seen.items():
        side.annotate(", ".join(map(str, numbers)), (x, -z), textcoords="offset points",
                      xytext=(0, 5 if z <= 0 else -11), ha="center", fontsize=8)
    zs = [-r.pos_frd_m[2] for r in v.rotors]
    lo, hi = min(zs + [-0.3]) - 0.1, max(zs + [0.3]) + 0.1
    side.set(xlim=(-reach, reach), ylim=(lo, hi), aspect="equal", xlabel="body x, forward (m)",
             ylabel="up from the CG (m)",
             title="side: CG on the surface (orange: wetting band)")
    handles = [plt.Line2D([], [], color=colours[t], lw=2.5, label=t) for t in colours
               if any(r.type.name == t for r in v.rotors)]
    side.legend(handles=handles, title="rotor type", fontsize=8, loc="upper right")
    fig.suptitle(f"hauv-sitl vehicle {v.name}: {v.n_rotors} rotors, "
                 f"{v.values['mass_kg']:g} kg")
    w, h = fig.get_figwidth(), fig.get_figheight()
    fig.subplots_adjust(left=0.8 / w, right=1.0 - 0.2 / w, bottom=0.7 / h, top=1.0 - 0.7 / h,
                        wspace=0.25)
    fig.savefig(png, dpi=90)
    plt.close(fig)


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(prog="hauv-sitl vehicle", description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True, metavar="show|list")
    sh = sub.add_parser("show", help="the resolved rotor table, mass and authority per medium")
    sh.add_argument("vehicle", nargs="?", default=None,
                    help=f"a shipped vehicle ({', '.join(vehicles.names())}) or a vehicle "
                         f"file (default {vehicles.DEFAULT})")
    sh.add_argument("--plot", default=None, metavar="PNG", help="draw the layout to PNG")
    sub.add_parser("list", help="the shipped vehicles")
    args = ap.parse_args(argv)
    if args.cmd == "list":
        for name in vehicles.names():
            print(f"{name:<10} {vehicles.load(name).doc}")
        return 0
    try:
        v = vehicles.load(args.vehicle)
    except vehicles.VehicleError as exc:
        print(f"hauv-sitl vehicle: {exc}", file=sys.stderr)
        return 2
    print(describe(v))
    if args.plot:
        try:
            import matplotlib  # noqa: F401
        except ImportError:
            print('hauv-sitl vehicle: --plot needs matplotlib: pip install -e ".[plot]"',
                  file=sys.stderr)
            return 2
        try:
            plot(v, args.plot)
        except (OSError, ValueError) as exc:
            print(f"hauv-sitl vehicle: cannot write {args.plot}: "
                  f"{getattr(exc, 'strerror', None) or exc}", file=sys.stderr)
            return 2
        print(f"plot: {args.plot}")
    return 0
