"""`hauv-sim plot LOG [-o PNG]`: a truth log drawn like the paper's Figs 6-7. Needs the plot
extra (`pip install -e ".[plot]"`, matplotlib).

Panels against sim time: north and east; height above the mean surface (negative: depth), and
in waves the local surface's elevation under the CG; pitch;
each rotor's speed; each rotor's wet state; motor current peaks, the rotors touching the water
apart from the dry ones (a dry rotor spinning up to carry a cut one's thrust draws the ESC's
limit; the cut is for the wet one). Time under water is shaded blue, surface crossings (a rotor
in the band) orange.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from hauv.series import spans
from sim.truthlog import (
    CURRENT_PEAK,
    OMEGA,
    WET,
    crossing_peaks,
    crossings,
    read,
    rotor_column,
    rotor_count,
)

if TYPE_CHECKING:
    from matplotlib.figure import Figure


def current_split(log: dict[str, list[float]]) -> tuple[list[float], list[float]]:
    """Per row, the largest current peak (A) of the rotors touching the water (wet in this
    row or the one before, as crossing_peaks counts them) and of the dry ones (0: none)."""
    n = rotor_count(log)
    wet = [log[rotor_column(WET, i)] for i in range(n)]
    peak = [log[rotor_column(CURRENT_PEAK, i)] for i in range(n)]
    touching, dry = [], []
    for k in range(len(log["t_s"])):
        w = [wet[i][k] > 0.0 or (k > 0 and wet[i][k - 1] > 0.0) for i in range(n)]
        touching.append(max([0.0, *(peak[i][k] for i in range(n) if w[i])]))
        dry.append(max([0.0, *(peak[i][k] for i in range(n) if not w[i])]))
    return touching, dry


def plot(log: dict[str, list[float]], png: str | Path, title: str = "") -> None:
    """Draw the log to png (its format from the extension)."""
    import matplotlib.pyplot as plt
    fig = figure(log, title)
    fig.savefig(png, dpi=90)
    plt.close(fig)


def figure(log: dict[str, list[float]], title: str = "") -> Figure:
    """The log's panels, as a matplotlib figure (the caller closes it)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = log["t_s"]
    n = rotor_count(log)
    wet = [log[rotor_column(WET, i)] for i in range(n)]
    under = [u < 0.0 for u in log["up_m"]]
    crossing = [any(0.0 < w[k] < 1.0 for w in wet) for k in range(len(t))]
    fig, axes = plt.subplots(6, 1, figsize=(11, 13), sharex=True,
                             gridspec_kw={"height_ratios": [1, 1.2, 1, 1.2, 0.9, 1]})
    for ax in axes:
        for a, b in spans(t, under):
            ax.axvspan(a, b, color="tab:blue", alpha=0.08, lw=0)
        for a, b in spans(t, crossing):
            ax.axvspan(a, b, color="tab:orange", alpha=0.35, lw=0)
        ax.grid(alpha=0.3)
    ax = axes[0]
    ax.plot(t, log["n_m"], label="north")
    ax.plot(t, log["e_m"], label="east")
    ax.set_ylabel("position (m)")
    ax.legend(loc="upper left", fontsize=8)
    ax = axes[1]
    ax.plot(t, log["up_m"], color="k", label="CG height")
    if any(log.get("surface_up_m", ())):  # waves: the local surface under the CG
        ax.plot(t, log["surface_up_m"], color="tab:blue", lw=0.8, label="local surface")
    else:
        ax.axhline(0.0, color="tab:blue", lw=1)
    ax.set_ylabel("height above\nsurface (m)")
    ax.legend(loc="upper right", fontsize=8)
    ax = axes[2]
    ax.plot(t, [-p for p in log["pitch_deg"]], color="tab:green", label="nose down")
    ax.plot(t, log["roll_deg"], color="tab:gray", lw=0.8, label="roll")
    ax.set_ylabel("attitude (deg)")
    ax.legend(loc="upper left", fontsize=8)
    ax = axes[3]
    for i in range(n):
        ax.plot(t, log[rotor_column(OMEGA, i)], lw=0.8, label=f"rotor {i + 1}")
    ax.set_yscale("symlog", linthresh=30.0)
    ax.set_ylabel("rotor speed\n(rad/s)")
    ax.legend(loc="upper left", fontsize=7, ncol=4)
    ax = axes[4]
    for i in range(n):
        ax.plot(t, [w + 1.2 * i for w in wet[i]], lw=0.9)
    ax.set_yticks([1.2 * i + 0.5 for i in range(n)], [f"{i + 1}" for i in range(n)],
                  fontsize=7)
    ax.set_ylabel("wet state\n(rotor; 0 air, 1 water)")
    ax = axes[5]
    touching, dry = current_split(log)
    wet_peak_a = crossing_peaks(log, crossings(log))[0]
    ax.plot(t, log["acc_up_peak_m_s2"], color="k", lw=0.8, ls=":",
            label="|vertical accel| (m/s²)")
    ax.plot(t, dry, color="tab:gray", lw=0.8,
            label="dry rotors (spin up to carry the cut ones' thrust)")
    ax.plot(t, touching, color="tab:blue", lw=1.4,
            label=f"rotors touching the water (the cut: at most {wet_peak_a:.1f} A "
                  "around the crossings)")
    ax.set_ylabel("motor current (A)\nlargest per row")
    ax.set_xlabel("time (s)")
    ax.legend(loc="upper left", fontsize=8)
    fig.suptitle(title or "hauv-sitl: ground truth (blue: under water; orange: crossing)")
    # fixed margins (inches): tight_layout measured every tick label, a third of the plot's time
    w, h = fig.get_figwidth(), fig.get_figheight()
    fig.subplots_adjust(left=1.1 / w, right=1.0 - 0.2 / w, bottom=0.6 / h, top=1.0 - 0.5 / h,
                        hspace=0.12)
    return fig


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="hauv-sim plot", description=__doc__.splitlines()[0])
    ap.add_argument("log", help="a truth log (hauv-sim --log FILE)")
    ap.add_argument("-o", "--output", default=None, help="PNG to write (default: LOG.png)")
    ap.add_argument("--title", default="")
    ap.add_argument("--window", default=None, metavar="T0:T1",
                    help="only the rows from T0 to T1 s of sim time (e.g. 7:10, a crossing)")
    args = ap.parse_args(argv)
    window = None
    if args.window is not None:
        a, colon, b = args.window.partition(":")
        try:
            window = (float(a), float(b))
        except ValueError:
            window = None
        if not colon or window is None or not window[0] < window[1]:
            print(f"hauv-sim plot: --window {args.window}: expected T0:T1 with T0 < T1 (s)",
                  file=sys.stderr)
            return 2
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        print('hauv-sim plot: needs matplotlib: pip install -e ".[plot]"', file=sys.stderr)
        return 2
    try:
        log = read(args.log)
    except (OSError, ValueError) as exc:
        print(f"hauv-sim plot: {exc}", file=sys.stderr)
        return 2
    if window is not None:
        keep = [k for k, t in enumerate(log["t_s"]) if window[0] <= t <= window[1]]
        log = {name: [col[k] for k in keep] for name, col in log.items()}
    if not log["t_s"]:
        print(f"hauv-sim plot: {args.log}: no rows" + (" in the window" if window else ""),
              file=sys.stderr)
        return 2
    out = args.output or str(Path(args.log).with_suffix(".png"))
    try:
        plot(log, out, args.title)
    except OSError as exc:
        print(f"hauv-sim plot: cannot write {out}: {exc.strerror}", file=sys.stderr)
        return 2
    except ValueError as exc:  # matplotlib: a format it cannot write
        print(f"hauv-sim plot: {out}: {exc}", file=sys.stderr)
        return 2
    print(out)
    return 0
