"""summary.png of a campaign, titled with its mission, seed and --vary ranges: histograms of
the crossing times, the crossing tilts and the deepest point (failed runs stacked in red), of
the height reversals, the rotor speeds over their limits and the estimate's error under
water (and its growth since the last GPS fix), then one row per varied parameter: the
parameter against the dive and breach crossing times and the breach tilt, failed runs marked
with a red cross. Needs matplotlib (the `plot` extra)."""

from __future__ import annotations

import re
from pathlib import Path

from sitl.sweep.campaign import RunRow, Vary
from sitl.sweep.out import figure

OK_DIVE, OK_BREACH, FAILED = "#1f77b4", "#ff7f0e", "#d62728"
TITLE_CHARS = 150  # a longer title (many --vary) goes on more lines
AXES_IN, GAP_IN, BOTTOM_IN = 2.6, 1.0, 0.6  # an axes' height, between rows, below (inches)


def _values(rows: list[RunRow], name: str, completed: bool) -> list[float]:
    return [x for r in rows if r.completed == completed and (x := figure(r, name)) is not None]


def _hist(ax, rows: list[RunRow], names: tuple[str, ...], colours: tuple[str, ...],
          labels: tuple[str, ...], unit: str) -> None:
    """Completed runs of each figure side by side, failed runs (any figure) in red."""
    data, cols, labs = [], [], []
    for name, colour, label in zip(names, colours, labels):
        data.append(_values(rows, name, True))
        cols.append(colour)
        labs.append(f"{label} (n={len(data[-1])})")
    failed = [x for name in names for x in _values(rows, name, False)]
    if failed:
        data.append(failed)
        cols.append(FAILED)
        labs.append(f"failed runs (n={len(failed)})")
    flat = [x for d in data for x in d]
    if not flat:
        ax.text(0.5, 0.5, "no such crossing", ha="center", va="center", transform=ax.transAxes)
        return
    lo = min(flat)
    ax.hist(data, bins=30, color=cols, label=labs, stacked=False,
            range=(lo, max(max(flat), lo + 0.01)))  # all alike (no reversal): a readable axis
    ax.set_xlabel(unit)
    ax.set_ylabel("runs")
    from matplotlib.ticker import MaxNLocator
    ax.yaxis.set_major_locator(MaxNLocator(integer=True))  # counts: whole numbers
    ax.legend(fontsize=8)


def _scatter(ax, rows: list[RunRow], param: str, name: str, colour: str, title: str) -> None:
    for ok, c, m, lab in ((True, colour, "o", "completed"), (False, FAILED, "x", "failed")):
        pts = [(dict(r.values)[param], x) for r in rows
               if r.completed == ok and (x := figure(r, name)) is not None]
        if pts:
            ax.scatter([p[0] for p in pts], [p[1] for p in pts], s=14 if ok else 40, c=c,
                       marker=m, label=f"{lab} ({len(pts)})", linewidths=1.5 if not ok else 0)
    ax.set_xlabel(param)
    ax.set_ylabel(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)


def wrap(title: str) -> list[str]:
    """The title's lines, at most TITLE_CHARS each where it can, broken after a ", " outside
    brackets (a range "[lo, hi]" stays on one line)."""
    lines: list[str] = []
    for part in re.split(r"(?<=,) (?![^\[]*\])", title):
        if lines and len(lines[-1]) + 1 + len(part) <= TITLE_CHARS:
            lines[-1] += " " + part
        else:
            lines.append(part)
    return lines


def plot(rows: list[RunRow], vary: tuple[Vary, ...], path: Path, title: str) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import MaxNLocator

    vary = tuple(v for v in vary if v.hi > v.lo)  # a value set for every run: no axis
    done = sum(r.completed for r in rows)
    lines = wrap(f"{title}: {done}/{len(rows)} runs completed")
    # fixed margins and gaps (inches) rather than tight_layout, which measured every tick
    # label of the twelve-plus axes and took half of the plot's time (2.2 of 4.7 s): every
    # label inside, and a row's tick labels and axis label clear of the next row's titles
    n_rows = 2 + len(vary)
    top_in = 0.15 + 0.25 * len(lines) + 0.35
    h = BOTTOM_IN + top_in + n_rows * AXES_IN + (n_rows - 1) * GAP_IN
    fig, axes = plt.subplots(n_rows, 4, figsize=(19, h), squeeze=False)
    a = axes[0]
    _hist(a[0], rows, ("dive_crossing_s", "breach_crossing_s"), (OK_DIVE, OK_BREACH),
          ("dive", "breach"), "crossing time, first rotor in to last out (s)")
    a[0].set_title("crossing times")
    _hist(a[1], rows, ("dive_tilt_deg", "breach_tilt_deg"), (OK_DIVE, OK_BREACH),
          ("dive", "breach"), "largest tilt during the crossing (deg)")
    a[1].set_title("crossing tilts")
    _hist(a[2], rows, ("max_depth_m",), (OK_DIVE,), ("deepest CG",), "depth (m)")
    a[2].set_title("deepest point")
    _hist(a[3], rows, ("peak_current_a",), (OK_DIVE,), ("run's highest",),
          "current of a wet rotor near a crossing (A)")
    a[3].set_title("crossing current peaks")
    b = axes[1]
    _hist(b[0], rows, ("dive_reversal_m", "breach_reversal_m"), (OK_DIVE, OK_BREACH),
          ("dive", "breach"), "largest move back the way it came, during the crossing (m)")
    b[0].set_title("height reversals")
    _hist(b[1], rows, ("rotor_limit_ratio",), (OK_DIVE,), ("run's highest",),
          "rotor speed over its medium's limit, outside the band")
    b[1].set_title("rotor speed limits")
    _hist(b[2], rows, ("est_err_m", "est_drift_m"), (OK_DIVE, OK_BREACH),
          ("error", "growth since the last GPS fix"),
          "largest horizontal error of the estimate under water (m)")
    b[2].set_title("the estimate under water")
    _hist(b[3], rows, ("dry_held_s",), (OK_DIVE,), ("run's longest",),
          "a rotor wholly in the air held below its air limit (s)")
    b[3].set_title("the cut's lag behind the medium")
    for k, v in enumerate(vary, start=2):
        row = axes[k]
        _scatter(row[0], rows, v.name, "dive_crossing_s", OK_DIVE, "dive crossing (s)")
        _scatter(row[1], rows, v.name, "breach_crossing_s", OK_BREACH, "breach crossing (s)")
        _scatter(row[2], rows, v.name, "breach_tilt_deg", OK_BREACH, "breach tilt (deg)")
        _scatter(row[3], rows, v.name, "peak_current_a", OK_DIVE, "peak current (A)")
    for ax in axes.flat:  # at most 6 labels an axis, none of 4 decimals: none overlaps
        ax.xaxis.set_major_locator(MaxNLocator(nbins=5, steps=[1, 2, 5, 10]))
    fig.suptitle("\n".join(lines), fontsize=13, y=1.0 - 0.15 / h, va="top")
    w = fig.get_figwidth()
    fig.subplots_adjust(left=0.85 / w, right=1.0 - 0.15 / w, bottom=BOTTOM_IN / h,
                        top=1.0 - top_in / h, wspace=0.25, hspace=GAP_IN / AXES_IN)
    fig.savefig(path, dpi=90)
    plt.close(fig)
