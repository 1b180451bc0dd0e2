"""What a tlog of ours says: the ground station's view of a flight (`hauv-gcs log summary`,
`hauv-gcs log plot`). Time is the vehicle's (ATTITUDE.time_boot_ms, the sim clock in lockstep);
positions are LOCAL_POSITION_NED from home on the surface; the medium and the wet rotors are
the NAMED_VALUE_INTs MEDIUM and WET, the navigation sources NAVSRC (hauv.navsource; a log of
a vehicle that sends none has none); rotor commands are SERVO_OUTPUT_RAW (1000-2000 us as
0-1 of the air maximum speed). The rotors are counted from the log itself (Flight.rotors): the
vehicle's CA_ROTOR_COUNT if a PARAM_VALUE of it was logged, else the highest SERVO_OUTPUT_RAW
channel that ever carried a value, else the highest WET bit seen.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from pymavlink import mavutil

from gcs.actions import mission_text
from gcs.client import MAX_ROTORS, ROTOR_COUNT, rotor_count_value, servo_channels
from hauv import navsource
from hauv.media import CROSSING, MEDIUM_NUMBER
from hauv.modes import name_of
from hauv.series import spans as _runs  # (start, end) of each run of true flags

CROSSING_NUMBER = MEDIUM_NUMBER[CROSSING]


@dataclass
class Flight:
    t_s: list[float] = field(default_factory=list)  # at each LOCAL_POSITION_NED
    n_m: list[float] = field(default_factory=list)
    e_m: list[float] = field(default_factory=list)
    up_m: list[float] = field(default_factory=list)
    att_t_s: list[float] = field(default_factory=list)
    roll_deg: list[float] = field(default_factory=list)
    pitch_deg: list[float] = field(default_factory=list)
    servo_t_s: list[float] = field(default_factory=list)
    # servo1..16's commands (0-1) at servo_t_s: rotor i + 1's is rotor[i]
    rotor: list[list[float]] = field(default_factory=lambda: [[] for _ in range(MAX_ROTORS)])
    servo_used: int = 0  # the highest SERVO_OUTPUT_RAW channel that ever carried a value
    rotor_param: int | None = None  # the vehicle's CA_ROTOR_COUNT, if the log holds it
    wet_t_s: list[float] = field(default_factory=list)
    wet: list[int] = field(default_factory=list)  # bit i: rotor i + 1 in water
    medium_t_s: list[float] = field(default_factory=list)
    medium: list[int] = field(default_factory=list)  # hauv.media.MEDIUM_NUMBER
    modes: list[tuple[float, str]] = field(default_factory=list)  # each change
    nav: list[tuple[float, int]] = field(default_factory=list)  # NAVSRC, each change
    armed: list[tuple[float, bool]] = field(default_factory=list)
    texts: list[tuple[float, str]] = field(default_factory=list)
    mission: tuple[int, int, int] | None = None  # the last MISSION_CURRENT: seq, total, state
    messages: int = 0

    @property
    def rotors(self) -> int:
        """How many rotors the log shows (motors 1 to n; 0: none): see rotors_from."""
        return self._rotors()[0]

    @property
    def rotors_from(self) -> str:
        """What the count is read from, in words ("" if the log shows no rotors)."""
        return self._rotors()[1]

    def _rotors(self) -> tuple[int, str]:
        if self.rotor_param is not None:
            return self.rotor_param, "the vehicle's CA_ROTOR_COUNT"
        if self.servo_used:
            return self.servo_used, "the highest SERVO_OUTPUT_RAW channel driven"
        wet = max(((w & (1 << MAX_ROTORS) - 1).bit_length() for w in self.wet), default=0)
        if wet:
            return wet, "the highest WET flag seen; no rotor count or commands in the log"
        return 0, ""


def read(path: str | Path) -> Flight:
    """The flight in a tlog: the messages of the vehicle whose autopilot heartbeat comes
    first (a tlog also holds the ground stations' side); ValueError if it holds none."""
    import math
    f, now = Flight(), 0.0
    vehicle: int | None = None
    log = mavutil.mavlink_connection(str(path), dialect="development")
    try:
        while (m := log.recv_match()) is not None:
            kind = m.get_type()
            if vehicle is None and kind == "HEARTBEAT" and m.get_srcComponent() == 1 \
                    and m.autopilot != mavutil.mavlink.MAV_AUTOPILOT_INVALID:
                vehicle = m.get_srcSystem()
            if kind == "BAD_DATA" or m.get_srcSystem() != vehicle:
                continue
            f.messages += 1
            if kind == "ATTITUDE":
                now = m.time_boot_ms / 1000.0
                f.att_t_s.append(now)
                f.roll_deg.append(math.degrees(m.roll))
                f.pitch_deg.append(math.degrees(m.pitch))
            elif kind == "LOCAL_POSITION_NED":
                f.t_s.append(m.time_boot_ms / 1000.0)
                f.n_m.append(m.x)
                f.e_m.append(m.y)
                f.up_m.append(-m.z)
            elif kind == "SERVO_OUTPUT_RAW":
                f.servo_t_s.append(now)
                f.servo_used = max(f.servo_used, servo_channels(m))
                for i in range(MAX_ROTORS):
                    pwm = getattr(m, f"servo{i + 1}_raw", 0)  # 9..16: MAVLink 2's extension
                    f.rotor[i].append(max(0.0, min(1.0, (pwm - 1000) / 1000.0)))
            elif kind == "PARAM_VALUE" and m.param_id == ROTOR_COUNT:
                n = rotor_count_value(m)
                f.rotor_param = n if n is not None else f.rotor_param
            elif kind == "NAMED_VALUE_INT" and m.name == navsource.NAME:
                if not f.nav or f.nav[-1][1] != m.value:
                    f.nav.append((m.time_boot_ms / 1000.0, m.value))
            elif kind == "NAMED_VALUE_INT" and m.name in ("WET", "MEDIUM"):
                ts, vs = (f.wet_t_s, f.wet) if m.name == "WET" else (f.medium_t_s, f.medium)
                ts.append(m.time_boot_ms / 1000.0)
                vs.append(m.value)
            elif kind == "HEARTBEAT" and m.get_srcComponent() == 1:
                name = name_of(m.custom_mode, m.autopilot) or f"Mode({m.custom_mode})"
                if not f.modes or f.modes[-1][1] != name:
                    f.modes.append((now, name))
                arm = bool(m.base_mode & 128)
                if not f.armed or f.armed[-1][1] != arm:
                    f.armed.append((now, arm))
            elif kind == "STATUSTEXT":
                f.texts.append((now, m.text))
            elif kind == "MISSION_CURRENT":
                f.mission = (m.seq, m.total, m.mission_state)
    finally:
        log.close()
    if not f.messages:
        raise ValueError(f"{path}: no MAVLink from an autopilot (is it a tlog?)")
    return f


def crossings(f: Flight) -> list[tuple[float, float]]:
    """(start, end) of each crossing of the surface: a stretch with rotors in both media
    between air on one side and water on the other. One that returns to where it came from
    (a rotor touching the water on the pad, a splash) is not a crossing."""
    t, med = f.medium_t_s, f.medium
    out = []
    for a, b in _runs(t, [v == CROSSING_NUMBER for v in med]) if med else []:
        before = [v for tk, v in zip(t, med, strict=True) if tk < a and v != CROSSING_NUMBER]
        after = [v for tk, v in zip(t, med, strict=True) if tk >= b and v != CROSSING_NUMBER]
        if before and after and before[-1] != after[0]:
            out.append((a, b))
    return out


def summary(f: Flight) -> str:
    """A few lines: span, rotors, modes, crossings, time under water and depth, the nav
    sources, mission, texts."""
    lines = []
    if f.t_s:
        lines.append(f"flight: {f.t_s[0]:.1f}-{f.t_s[-1]:.1f} s, highest {max(f.up_m):.2f} m, "
                     f"deepest {max(0.0, -min(f.up_m)):.2f} m")
        under = _runs(f.t_s, [u < 0.0 for u in f.up_m])
        if under:
            lines.append(f"under water {sum(b - a for a, b in under):.1f} s in "
                         f"{len(under)} stretch(es)")
    lines.append(f"rotors: {f.rotors} (from {f.rotors_from})" if f.rotors
                 else "rotors: none shown (no CA_ROTOR_COUNT, SERVO_OUTPUT_RAW or WET)")
    cross = crossings(f)
    lines.append("crossings (the vehicle's estimate: rotors in both media): "
                 + (", ".join(f"{b - a:.2f} s at {a:.1f} s" for a, b in cross) or "none"))
    if f.modes:
        lines.append("modes: " + " > ".join(f"{name} ({t:.1f} s)" for t, name in f.modes))
    if f.nav:
        lines.append("nav: " + " > ".join(f"{navsource.words(bits)} ({t:.1f} s)"
                                          for t, bits in f.nav))
    if f.mission is not None:
        lines.append("mission: " + mission_text(*f.mission))
    lines.append(f"messages from the vehicle: {f.messages}, status texts: {len(f.texts)}"
                 + (f", last: {f.texts[-1][1]!r}" if f.texts else ""))
    return "\n".join(lines)


def plot(f: Flight, png: str | Path, title: str = "") -> None:
    """North/east, height (negative: depth), attitude, rotor commands and wet state against
    time; under water shaded blue, crossings orange, mode changes marked."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(5, 1, figsize=(11, 12), sharex=True,
                             gridspec_kw={"height_ratios": [1, 1.2, 1, 1.2, 0.9]})
    under = _runs(f.t_s, [u < 0.0 for u in f.up_m]) if f.t_s else []
    cross = _runs(f.medium_t_s, [v == CROSSING_NUMBER for v in f.medium]) if f.medium else []
    for ax in axes:
        for a, b in under:
            ax.axvspan(a, b, color="tab:blue", alpha=0.08, lw=0)
        for a, b in cross:
            ax.axvspan(a, b, color="tab:orange", alpha=0.35, lw=0)
        for t, _ in f.modes[1:]:
            ax.axvline(t, color="k", lw=0.4, alpha=0.4)
        ax.grid(alpha=0.3)
    axes[0].plot(f.t_s, f.n_m, label="north")
    axes[0].plot(f.t_s, f.e_m, label="east")
    axes[0].set_ylabel("position (m)")
    axes[0].legend(loc="upper left", fontsize=8)
    axes[1].plot(f.t_s, f.up_m, color="k")
    axes[1].axhline(0.0, color="tab:blue", lw=1)
    axes[1].set_ylabel("height above\nsurface (m)")
    for t, name in f.modes:
        axes[1].annotate(name, (t, 1.0), xycoords=("data", "axes fraction"), fontsize=7,
                         rotation=90, va="top", ha="right")
    axes[2].plot(f.att_t_s, [-p for p in f.pitch_deg], color="tab:green", label="nose down")
    axes[2].plot(f.att_t_s, f.roll_deg, color="tab:gray", lw=0.8, label="roll")
    axes[2].set_ylabel("attitude (deg)")
    axes[2].legend(loc="upper left", fontsize=8)
    n = f.rotors
    for i in range(n):
        axes[3].plot(f.servo_t_s, f.rotor[i], lw=0.8, label=f"rotor {i + 1}")
    axes[3].set_ylabel("rotor command\n(of max air speed)")
    if n:
        axes[3].legend(loc="upper left", fontsize=7 if n <= 8 else 6, ncol=4 if n <= 8 else 8)
    for i in range(n):
        axes[4].step(f.wet_t_s, [((w >> i) & 1) + 1.2 * i for w in f.wet], lw=0.9, where="post")
    axes[4].set_yticks([1.2 * i + 0.5 for i in range(n)], [f"{i + 1}" for i in range(n)],
                       fontsize=7 if n <= 8 else 5)
    axes[4].set_ylabel("wet (rotor)")
    axes[4].set_xlabel("vehicle time (s)")
    fig.suptitle(title or "hauv-gcs: the ground station's view (blue: under water; orange: "
                          "crossing)")
    # fixed margins (inches): tight_layout measured every tick label, a third of the plot's time
    w, h = fig.get_figwidth(), fig.get_figheight()
    fig.subplots_adjust(left=1.1 / w, right=1.0 - 0.2 / w, bottom=0.6 / h, top=1.0 - 0.5 / h,
                        hspace=0.12)
    fig.savefig(png, dpi=90)
    plt.close(fig)
