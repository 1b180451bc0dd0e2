"""A scripted replay of the simulator core, frame by frame, as text: every number it keeps and
reports (state, motors, battery, sensor state, each frame's output, the HIL datagram's bytes,
the decoded replies, the truth log's rows) across its regimes, for comparing two builds of the
sim exactly (tests/test_sim_replay.py).

Scenarios (each a vehicle and a world): on the pad, spin-up and a climb in air; a drop from
the air through the surface band, a breach at full command cut for a moment (the ESCs brake
at their limit); a dive from under water with the DVL and the acoustic fix; waves with a
current and the aids, truth every frame; a sloped floor to settle on, with the stage timers
on; held in the hand, two substeps a frame and ideal motors; a battery drawn past empty; and
the UDP server in lockstep against a scripted autopilot thread. The commands come from the
script and a small attitude loop on the true state, so two builds that agree on the state
agree on the commands.

Only sim's public entry points are used (Simulator, HilCodec, SimServer, TruthLog), so it
runs against an older tree as well: `PYTHONPATH=OLD python tests/helpers/simreplay.py OUT`.
"""

from __future__ import annotations

import hashlib
import math
import socket
import sys
import tempfile
import threading
from collections.abc import Callable, Iterator
from pathlib import Path

from pymavlink.dialects.v20 import common as mavlink

TILTED_VEHICLE = (
    "base: naviator\n"
    "rotor_types:\n  small: {k_t_m4: 1.0e-5, k_q_m5: 1.2e-7, rotor_inertia_kg_m2: 3.0e-5}\n"
    "rotors:\n"
    "  - {x_m: 0.2, y_m: 0.2, z_m: -0.05, spin: ccw, axis: [0.3, 0.0, -1.0]}\n"
    "  - {x_m: -0.2, y_m: -0.2, z_m: -0.05, spin: ccw, axis: [0.0, -0.2, -1.0]}\n"
    "  - {x_m: 0.2, y_m: -0.2, z_m: 0.05, spin: cw, axis: [-0.1, 0.4, -1.0]}\n"
    "  - {x_m: -0.2, y_m: 0.2, z_m: 0.05, spin: cw, type: small}\n")
WAVES = {"wave_hs_m": 0.3, "wave_tp_s": 2.5, "wave_spread_deg": 20.0, "current_n_m_s": 0.2,
         "current_e_m_s": -0.1, "dvl_enabled": 1, "usbl_enabled": 1}
EMPTY = {"battery_soc_initial": 0.02, "battery_capacity_mah": 10.0}  # drawn past empty
AIDS = {"dvl_enabled": 1, "usbl_enabled": 1}
SLOPE = {"floor_slope_deg": 10.0, "floor_downhill_deg": 30.0, "floor_ref_n_m": 5.0,
         "floor_ref_e_m": 5.0}


def f(x: object) -> str:
    """Exact text of a number or a nest of them (repr keeps every bit of a float)."""
    if isinstance(x, bool) or x is None:
        return repr(x)
    if isinstance(x, float):
        return repr(x)
    if isinstance(x, int):
        return repr(int(x))
    if isinstance(x, (bytes, bytearray)):
        return bytes(x).hex()
    if isinstance(x, (list, tuple)):
        return "(" + ",".join(f(v) for v in x) + ")"
    raise TypeError(f"not a number: {type(x)}")


def fields(obj: object, names: str) -> str:
    """The named attributes of obj, exactly (None: '-')."""
    if obj is None:
        return "-"
    return "{" + ",".join(f"{n}={f(getattr(obj, n))}" for n in names.split()) + "}"


IMU = ("time_usec accel_frd_m_s2 gyro_frd_rad_s mag_frd_gauss abs_pressure_hpa "
       "pressure_alt_m temperature_degc")
GPS = "time_usec fix_type lat_e7 lon_e7 alt_amsl_mm vel_ned_cm_s eph_cm epv_cm satellites"
ESC = "omega_rad_s current_a bus_voltage_v bus_current_a"
BAT = "cells voltage_v current_a consumed_mah energy_j soc"
ROT = "omega_rad_s current_a thrust_n wet"
TRUTH = ("pos_ned_m vel_ned_m_s quat rate_frd_rad_s specific_force_frd_m_s2 lat_deg lon_deg "
         "alt_amsl_m rotor_depths_m surface_up_m")
DVL = ("time_usec sent_usec vel_frd_m_s cov_frd_m2_s2 fom_m_s altitude_m altitude_std_m beams "
       "range_min_m range_max_m true_vel_frd_m_s axis_frd")
FIX = ("time_usec sent_usec pos_ne_m lat_e7 lon_e7 horiz_accuracy_m slant_range_m satellites "
       "outlier true_ne_m")


def frame_text(sim, data: bytes) -> str:
    """One frame of a Simulator after its step, and the datagram of its output."""
    out = sim.output
    mb, b, se, body = sim.motors, sim.battery, sim.sensors, sim.body
    tr = out.truth
    parts = [
        f"k={out.frame} t={f(out.time_s)} us={out.time_usec} simt={f(sim.time_s)}",
        "s=" + f(list(body.state)), "acc=" + f(tuple(sim.accel_ned_m_s2)),
        "imm=" + f(body.immersion),
        "mot=" + f((list(mb.omega_rad_s), list(mb.current_a), list(mb.torque_nm), list(mb.duty),
                    list(mb._integ), mb.bus_current_a)),
        "bat=" + f((b.soc, b.voltage_v, b.current_a, b.consumed_mah, b.energy_j)),
        "sen=" + f((list(se.gyro_bias), list(se.accel_bias), list(se.gps_err), se.gps_fix,
                    se.next_gps_s)),
        "imu=" + fields(out.imu, IMU), "gps=" + fields(out.gps, GPS),
        "esc=" + fields(out.esc, ESC), "batr=" + fields(out.battery, BAT),
        "truth=" + fields(tr, TRUTH), "trot=" + fields(None if tr is None else tr.rotors, ROT),
        "dvl=" + fields(out.dvl, DVL), "fix=" + fields(out.fix, FIX),
        "rot=" + fields(sim.rotors(), ROT),
        "depths=" + f(list(body.rotor_depths_m(t=sim.time_s))),
        "up=" + f(sim.surface_up_m()),
        "dgram=" + data.hex(),
    ]
    return " ".join(parts)


def attitude_loop(sim, base: float, k_att: float = 0.6, k_rate: float = 0.08) -> list[float]:
    """Each rotor's command: base and a small PD on roll and pitch (true state), by the
    rotor's lever arm."""
    s = sim.body.state
    qw, qx, qy, qz, p, q = s[6], s[7], s[8], s[9], s[10], s[11]
    roll = math.atan2(2 * (qw * qx + qy * qz), 1 - 2 * (qx * qx + qy * qy))
    pitch = math.asin(max(-1.0, min(1.0, 2 * (qw * qy - qz * qx))))
    tx = -k_att * roll - k_rate * p
    ty = -k_att * pitch - k_rate * q
    out = []
    for r in sim.model.rotors:
        x, y, _ = r.pos_frd_m
        out.append(base + (-y * tx + x * ty) * 4.0)
    return out


def _reply(mav, usec: int, controls: list[float], armed: bool) -> bytes:
    msg = mavlink.MAVLink_hil_actuator_controls_message(
        usec, (list(controls) + [0.0] * 16)[:16], 128 if armed else 0, 0)
    return msg.pack(mav)


def _core(name: str, vehicle: str | None, overrides: dict | None, start, frames: int,
          plan: Callable[[int, object], tuple[float, bool]], tmp: Path, **kw) -> Iterator[str]:
    from sim.dynamics import Effects
    from sim.hil import HilCodec
    from sim.model import load_config
    from sim.simulator import Simulator
    from sim.truthlog import TruthLog

    effects = kw.pop("effects", None)
    held_until = kw.pop("held_until", 0)
    timed = kw.pop("timed", False)
    cfg = load_config(vehicle_file=vehicle, overrides=overrides)
    sim = Simulator(cfg, start_ned_m=start, seed=7, effects=Effects(**effects) if effects
                    else None, **kw)
    codec = HilCodec()
    if timed:  # the stage timers' path (the in-process bench's)
        spent: dict[str, float] = {}
        sim.stage_timer = codec.stage_timer = lambda k, s: spent.__setitem__(k, s)
    ap = mavlink.MAVLink(None, 1, 1)
    logf = tmp / f"{name}.csv"
    log = TruthLog(logf, len(sim.model.rotors), 50.0)
    yield f"== {name}"
    sim.held = held_until > 0
    sim.step([0.0] * len(sim.model.rotors), False)
    for k in range(frames):
        if k == held_until:
            sim.held = False
        data = codec.frame(sim.output)
        yield frame_text(sim, data)
        base, armed = plan(k, sim)
        cmd = attitude_loop(sim, base)
        if k % 97 == 13:  # garbage and a reply stamped 0, counted or taken as the server would
            got = codec.decode(b"\x00\x01garbage" + _reply(ap, 0, cmd, armed))
        else:
            got = codec.decode(_reply(ap, sim.time_usec, cmd, armed))
        yield "dec=" + f([(r.time_usec, tuple(r.controls), r.armed) for r in got]) + \
            f" bad={codec.bad_datagrams},{codec.bad_messages},{codec.invalid_controls}"
        r = got[-1]
        sim.step(list(r.controls[:len(sim.model.rotors)]), r.armed)
        log.step(sim, r.armed)
    log.close()
    yield "log=" + logf.read_text().replace("\n", "|")


def pad_climb(k: int, sim) -> tuple[float, bool]:
    if k < 80:
        return 0.0, False
    return min(0.62 if len(sim.model.rotors) == 8 else 0.95, 0.003 * (k - 80)), True


def splash(k: int, sim) -> tuple[float, bool]:
    if 700 <= k < 720:
        return 0.0, True  # cut at full speed: the ESCs brake at their current limit
    return (0.0 if k < 500 else 1.0), True  # dropped in, then full command: the breach


def dive(k: int, sim) -> tuple[float, bool]:
    return (0.1 if k < 300 else 1.0), True  # under water, then full command: the breach


def waves(k: int, sim) -> tuple[float, bool]:
    return (0.42 if k < 300 else 0.75), True


def settle(k: int, sim) -> tuple[float, bool]:
    return (0.0, False) if k < 300 else (0.05, True)


def hover(k: int, sim) -> tuple[float, bool]:
    return 0.5, True


def scenarios(tmp: Path, vehicle_file: Path, short: bool = False) -> Iterator[str]:
    """Every scenario's lines (short: fewer frames, for the test)."""
    n = (lambda x: x // 3) if short else (lambda x: x)
    yield from _core("pad", None, None, None, n(900), pad_climb, tmp)
    yield from _core("splash", None, None, (5.0, 5.0, -0.7), n(1500), splash, tmp)
    yield from _core("dive", None, AIDS, (5.0, 5.0, 1.5), n(1000), dive, tmp)
    yield from _core("waves", None, WAVES, (5.0, 5.0, -0.25), n(900), waves, tmp,
                     truth_rate_hz=400.0)
    yield from _core("floor", None, SLOPE, (5.0, 5.0, 2.5), n(600), settle, tmp,
                     yaw_rad=0.5, pitch_rad=0.2, timed=True)
    yield from _core("held", None, None, (5.0, 5.0, -2.0), n(300), hover, tmp, substeps=2,
                     held_until=n(100), effects={"ideal_motors": True, "gyroscopic": False})
    yield from _core("empty", None, EMPTY, None, n(900), pad_climb, tmp)
    for veh in ("hydrone", "flatquad", str(vehicle_file)):
        tag = Path(veh).stem
        yield from _core(f"{tag} pad", veh, None, None, n(700), pad_climb, tmp)
        yield from _core(f"{tag} splash", veh, None, (5.0, 5.0, -0.7), n(1200), splash, tmp)
        yield from _core(f"{tag} dive", veh, None, (5.0, 5.0, 1.5), n(800), dive, tmp)
        yield from _core(f"{tag} waves", veh, WAVES, (5.0, 5.0, -0.25), n(500), waves, tmp)
    yield from server(tmp, 0.4 if short else 1.0)


def server(tmp: Path, seconds: float) -> Iterator[str]:
    """The UDP shell in lockstep against a scripted autopilot thread: every datagram it sent,
    what the server counted, and its truth log."""
    from sim.model import load_config
    from sim.server import SimServer
    from sim.simulator import Simulator
    from sim.truthlog import TruthLog

    sim = Simulator(load_config(), seed=3, truth_rate_hz=50.0)
    peer = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    peer.bind(("127.0.0.1", 0))
    peer.settimeout(10.0)
    srv = SimServer(sim, peer.getsockname(), speedup=0.0, resend_s=5.0)
    logf = tmp / "server.csv"
    log = TruthLog(logf, len(sim.model.rotors), 50.0)
    srv.on_step = log.step
    got: list[bytes] = []

    def answer() -> None:
        mav = mavlink.MAVLink(None, 1, 1)
        mav.robust_parsing = True
        k = 0
        try:
            while True:
                data, addr = peer.recvfrom(65535)
                if data == b"end":
                    return
                got.append(data)
                for m in mav.parse_buffer(data) or []:
                    if m.get_msgId() == mavlink.MAVLINK_MSG_ID_HIL_SENSOR:
                        base, armed = pad_climb(k, sim)
                        cmd = [base] * len(sim.model.rotors)
                        peer.sendto(_reply(mav, m.time_usec, cmd, armed), addr)
                        k += 1
        except (TimeoutError, OSError):
            return

    th = threading.Thread(target=answer, daemon=True)
    th.start()
    try:
        srv.run(duration_s=seconds)
    finally:
        srv.sock.sendto(b"end", peer.getsockname())  # after every frame: read them all
        th.join(timeout=15.0)
        srv.close()
        log.close()
        peer.close()
    yield "== server"
    for data in got:
        yield data.hex()
    c = srv.counters()
    yield "counters=" + f((c["frames"], c["resends"], c["stale_replies"], c["late_frames"],
                           c["datagrams_in"], c["bad_datagrams"], c["bad_messages"],
                           c["invalid_controls"], c["t_s"], c["n_m"], c["e_m"], c["up_m"]))
    yield "log=" + logf.read_text().replace("\n", "|")


def replay(short: bool = False) -> list[str]:
    """All scenarios' lines."""
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        veh = tmp / "tilted.yaml"
        veh.write_text(TILTED_VEHICLE)
        return list(scenarios(tmp, veh, short))


def digests(lines: list[str], block: int = 50) -> list[str]:
    """(scenario name, sha256 of each block of lines) as text: where two replays part."""
    out, h, name, n = [], hashlib.sha256(), "", 0
    for line in lines:
        if line.startswith("== "):
            if n:
                out.append(f"{name} {h.hexdigest()[:16]}")
            name, h, n = line[3:], hashlib.sha256(), 0
            continue
        h.update(line.encode())
        h.update(b"\n")
        n += 1
        if n % block == 0:
            out.append(f"{name} {h.hexdigest()[:16]}")
            h = hashlib.sha256()
    if n % block:
        out.append(f"{name} {h.hexdigest()[:16]}")
    return out


if __name__ == "__main__":
    short = "--short" in sys.argv
    lines = replay(short)
    Path(sys.argv[1]).write_text("\n".join(lines) + "\n")
    print(f"{len(lines)} lines", file=sys.stderr)
