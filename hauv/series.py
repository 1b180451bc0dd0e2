"""Small helpers on time series, shared by the sim's truth-log plots and the GCS's tlog view."""

from __future__ import annotations


def spans(t: list[float], flags: list[bool]) -> list[tuple[float, float]]:
    """The (start, end) times of the runs where flags is true."""
    out, start = [], None
    for ti, f in zip(t, flags, strict=True):
        if f and start is None:
            start = ti
        elif not f and start is not None:
            out.append((start, ti))
            start = None
    if start is not None:
        out.append((start, t[-1]))
    return out
