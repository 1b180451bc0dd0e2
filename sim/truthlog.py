"""The simulator's ground-truth log: a CSV row every 1/rate s of sim time, with the peaks of
vertical acceleration and motor current over the frames since the last row (so a spike
between rows is not lost). `read` loads it back as columns.

Columns: t_s; n_m, e_m, up_m (CG above the surface); roll_deg, pitch_deg, yaw_deg; vn, ve, vu
(m/s); acc_up_peak_m_s2 (largest |vertical acceleration|, m/s^2); bus_peak_a (largest motor
current drawn from the battery, all motors together, A); armed; then per motor N = 1, 2, ...
(motor order, numbered from 1 as ArduPilot's and QGroundControl's motors are): omegaN_rad_s,
current_peakN_a (the largest motoring current: braking current is negative and not counted),
wetN (0 air .. 1 water), depthN_m (hub, under the local surface); surface_up_m (the local
surface's elevation under the CG: 0 in the calm pool). After those (FLOOR_COLUMNS, every log
of this release): floor_depth_m (the floor's depth under the CG, sim.floor) and clearance_m
(the lowest contact point's height over the floor under it: feet, rotor hubs, column ends;
0 touching, negative pressed in). With the DVL on (DVL_COLUMNS): its last report sent,
held: dvl_t_s (its ping's time), dvl_vx/vy/vz_m_s (reported, body FRD, the sensor point's),
dvl_true_vx/vy/vz_m_s (the truth then), dvl_alt_m, dvl_fom_m_s, and dvl_lock (the last ping
locked, 0/1); with the acoustic fix on (FIX_COLUMNS): fix_t_s (measured), fix_n_m, fix_e_m
(reported), fix_true_n_m, fix_true_e_m (the transponder then), fix_std_m (stated); nan before
the first. `columns(n)` are the columns every log has; `read` also takes a log of the
releases that numbered the motors from 0, renamed to these columns, and one without the later
columns.
"""

from __future__ import annotations

import csv
import math
import re
from pathlib import Path
from typing import IO, TYPE_CHECKING

from hauv.frames import euler_321, rotation

if TYPE_CHECKING:
    from sim.model import Model
    from sim.output import FrameOutput
    from sim.simulator import Simulator


OMEGA, CURRENT_PEAK, WET, DEPTH = "omega{}_rad_s", "current_peak{}_a", "wet{}", "depth{}_m"
FLOOR_COLUMNS = ("floor_depth_m", "clearance_m")
DVL_COLUMNS = ("dvl_t_s", "dvl_vx_m_s", "dvl_vy_m_s", "dvl_vz_m_s", "dvl_true_vx_m_s",
               "dvl_true_vy_m_s", "dvl_true_vz_m_s", "dvl_alt_m", "dvl_fom_m_s", "dvl_lock")
FIX_COLUMNS = ("fix_t_s", "fix_n_m", "fix_e_m", "fix_true_n_m", "fix_true_e_m", "fix_std_m")
ROTOR_FIELDS = (OMEGA, CURRENT_PEAK, WET, DEPTH)
_ROTOR_COLUMN = re.compile(r"^(omega|current_peak|wet|depth)(\d+)(_rad_s|_a|_m|)$")


def rotor_column(field: str, i: int) -> str:
    """The column of motor index i (0-based, as the wire counts) for field (OMEGA,
    CURRENT_PEAK, WET or DEPTH): named with the motor's number, i + 1."""
    return field.format(i + 1)


def rotor_count(log: dict[str, list[float]] | dict[str, float]) -> int:
    """How many rotors a log (or one of its rows) has columns for."""
    return sum(1 for k in log if k.startswith("wet"))


def columns(n_rotors: int) -> list[str]:
    cols = ["t_s", "n_m", "e_m", "up_m", "roll_deg", "pitch_deg", "yaw_deg", "vn_m_s",
            "ve_m_s", "vu_m_s", "acc_up_peak_m_s2", "bus_peak_a", "armed"]
    for i in range(n_rotors):
        cols += [rotor_column(f, i) for f in ROTOR_FIELDS]
    return [*cols, "surface_up_m"]


def renumbered(head: list[str]) -> list[str]:
    """A header whose motor columns count from 0 (wet0, ...) renamed to count from 1."""
    if "wet0" not in head:
        return head
    out = []
    for h in head:
        m = _ROTOR_COLUMN.match(h)
        out.append(f"{m[1]}{int(m[2]) + 1}{m[3]}" if m else h)
    return out


def log_columns(n_rotors: int, dvl: bool = False, fix: bool = False) -> list[str]:
    """The header TruthLog writes: columns(n), the floor's, and the aids' that are on."""
    return [*columns(n_rotors), *FLOOR_COLUMNS, *(DVL_COLUMNS if dvl else ()),
            *(FIX_COLUMNS if fix else ())]


def clearance_m(sim: Simulator) -> float:
    """How high the lowest contact point is over the floor under it (m; < 0: pressed in)."""
    s, floor = sim.body.state, sim.floor
    n, e, d = s[:3]
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = rotation(*s[6:10])
    pts = sim.model.contact_pts_frd_m
    if floor.is_flat:  # the same depth under every point
        ref = floor.depth_ref_m
        return min([ref - (d + r20 * x + r21 * y + r22 * z) for x, y, z in pts])
    return min([floor.depth_m(n + r00 * x + r01 * y + r02 * z, e + r10 * x + r11 * y + r12 * z)
                - (d + r20 * x + r21 * y + r22 * z) for x, y, z in pts])


class TruthLog:
    def __init__(self, path: str | Path, n_rotors: int, rate_hz: float = 50.0) -> None:
        """The header is written with the first row (or at close), when the sim says which
        aids are on."""
        self.period_s = 1.0 / rate_hz
        self._f: IO[str] = open(path, "w", newline="")  # noqa: SIM115 - closed by close()
        self._w = csv.writer(self._f)
        self._head = False
        self._n = n_rotors
        self._dvl: list[str] = []
        self._fix: list[str] = []
        self._next_s = 0.0
        self._acc_peak = 0.0
        self._bus_peak = 0.0
        self._cur_peak = [0.0] * n_rotors
        # a row's numbers, formatted as its columns are (columns(n), the floor's), in one go
        self._fmt = ",".join(["%.4f"] * 4 + ["%.3f"] * 3 + ["%.4f"] * 3 + ["%.3f", "%.3f", "%d"]
                             + ["%.2f", "%.3f", "%.3f", "%.4f"] * n_rotors + ["%.4f"] * 3)

    def step(self, sim: Simulator, armed: bool) -> None:
        """Call after each frame."""
        if not self._head:
            self._w.writerow(log_columns(self._n, sim.dvl is not None, sim.usbl is not None))
            self._head = True
            self._dvl = ["nan"] * (len(DVL_COLUMNS) - 1) if sim.dvl is not None else []
            self._fix = ["nan"] * len(FIX_COLUMNS) if sim.usbl is not None else []
        if self._dvl or self._fix:
            self._hold(sim)
        a = abs(sim.accel_ned_m_s2[2])
        if a > self._acc_peak:
            self._acc_peak = a
        mb = sim.motors
        if mb.bus_current_a > self._bus_peak:
            self._bus_peak = mb.bus_current_a
        peaks = self._cur_peak = [c if c > p else p for c, p in zip(mb.current_a,
                                                                   self._cur_peak)]
        if sim.time_s + 1e-9 < self._next_s:
            return
        self._next_s = sim.time_s + self.period_s
        s = sim.body.state
        roll, pitch, yaw = euler_321(*s[6:10])
        r = sim.rotors()
        depths = sim.body.rotor_depths_m(t=sim.time_s)
        vals = [sim.time_s, s[0], s[1], -s[2], math.degrees(roll), math.degrees(pitch),
                math.degrees(yaw), s[3], s[4], -s[5], self._acc_peak, self._bus_peak,
                int(armed)]
        for i in range(self._n):
            vals += (r.omega_rad_s[i], peaks[i], r.wet[i], depths[i])
        vals += (sim.surface_up_m(), sim.floor.depth_m(s[0], s[1]), clearance_m(sim))
        # as csv.writer writes it (no field needs quoting): joined by commas, CRLF
        line = self._fmt % tuple(vals)
        if sim.dvl is not None:
            ping = sim.dvl.last_ping
            line += "".join("," + x for x in self._dvl)
            line += f",{int(ping is not None and ping.locked)}"
        line += "".join("," + x for x in self._fix)
        self._f.write(line + "\r\n")
        self._f.flush()  # a reader (the pytest plugin's truth()) sees every row at once
        self._acc_peak = self._bus_peak = 0.0
        self._cur_peak = [0.0] * self._n

    def _hold(self, sim: Simulator) -> None:
        """Keep the DVL report and the acoustic fix sent in this frame, if any."""
        try:
            out: FrameOutput = sim.output
        except RuntimeError:  # before the first frame
            return
        if out.dvl is not None:
            r = out.dvl
            self._dvl = [f"{r.time_usec * 1e-6:.4f}", *(f"{v:.5f}" for v in r.vel_frd_m_s),
                         *(f"{v:.5f}" for v in r.true_vel_frd_m_s), f"{r.altitude_m:.4f}",
                         f"{r.fom_m_s:.5f}"]
        if out.fix is not None:
            f = out.fix
            self._fix = [f"{f.time_usec * 1e-6:.4f}", *(f"{v:.4f}" for v in f.pos_ne_m),
                         *(f"{v:.4f}" for v in f.true_ne_m), f"{f.horiz_accuracy_m:.4f}"]

    def close(self) -> None:
        if not self._head:
            self._w.writerow(log_columns(self._n))
            self._head = True
        self._f.close()


def read(path: str | Path) -> dict[str, list[float]]:
    """The log as {column: values}; ValueError if it is not one of ours."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    if not rows or rows[0][:4] != ["t_s", "n_m", "e_m", "up_m"]:
        raise ValueError(f"{path}: not a hauv-sim truth log")
    head = renumbered(rows[0])
    out: dict[str, list[float]] = {h: [] for h in head}
    for row in rows[1:]:
        if len(row) != len(head):
            break  # a last row cut short by a kill
        for h, x in zip(head, row, strict=True):
            out[h].append(float(x))
    return out


def pad_reach_m(model: Model) -> float:
    """How far from home (north or east, m) the CG of a vehicle over the pad can be: half the
    deck and the rotors' reach (0: no pad)."""
    return model.pad_half_m + model.wet_r_m if model.pad_half_m > 0.0 else 0.0


def over_pad(n_m: float, e_m: float, pad_m: float) -> bool:
    """Whether a CG at (n_m, e_m) is over the pad (pad_m: pad_reach_m)."""
    return pad_m > 0.0 and abs(n_m) < pad_m and abs(e_m) < pad_m


def crossings(log: dict[str, list[float]], pad_m: float = 0.0) -> list[tuple[float, float]]:
    """(start, end) times of each surface crossing: from the first rotor into the band (or the
    rotors in different media) to the last one out. Over the pad (pad_m: pad_reach_m of the
    log's world; 0 counts everywhere) none: a rotor wetted there is a wave over the deck."""
    t = log["t_s"]
    wet_cols = [log[rotor_column(WET, i)] for i in range(rotor_count(log))]
    out, start = [], None
    for k, tk in enumerate(t):
        wet = [w[k] for w in wet_cols]
        mixed = not over_pad(log["n_m"][k], log["e_m"][k], pad_m) and (
            any(0.0 < w < 1.0 for w in wet) or (max(wet) >= 1.0 and min(wet) <= 0.0))
        if mixed and start is None:
            start = tk
        elif not mixed and start is not None:
            out.append((start, tk))
            start = None
    return out


def crossing_peaks(log: dict[str, list[float]], spans: list[tuple[float, float]],
                   margin_s: float = 0.3) -> tuple[float, float, float]:
    """Around the crossings: the largest motoring current (A) of a rotor touching the water
    (the paper's spike; a dry rotor spinning up to take over a cut one's thrust reaches the
    25 A ESC limit either way), the largest current of all motors together (A), and the
    largest |vertical acceleration| (m/s^2)."""
    t = log["t_s"]
    n = rotor_count(log)
    wet = [log[rotor_column(WET, i)] for i in range(n)]
    peak = [log[rotor_column(CURRENT_PEAK, i)] for i in range(n)]
    cur = acc = bus = 0.0
    for k, tk in enumerate(t):
        if any(a - margin_s <= tk <= b + margin_s for a, b in spans):
            wet_now = [i for i in range(n) if wet[i][k] > 0.0 or (k > 0 and wet[i][k - 1] > 0.0)]
            cur = max(cur, *(peak[i][k] for i in wet_now), 0.0)
            acc = max(acc, log["acc_up_peak_m_s2"][k])
            bus = max(bus, log["bus_peak_a"][k])
    return cur, bus, acc
