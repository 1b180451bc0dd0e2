"""What each hauv-gcs command does on a connected vehicle (gcs.client.Vehicle) and prints:
flying, status and watch, the mission, parameters, and a recorded tlog (no vehicle). The
arguments come checked from gcs/cli.py, which parses them."""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

from gcs import actions as act
from gcs.client import ROTOR_COUNT, GcsError, Vehicle, floor_m
from gcs.paramfile import ParamFileError
from hauv import mission as msn
from hauv import missionfile as mf
from hauv import navsource
from hauv.media import MEDIUM_NAME
from hauv.modes import PX4


def _say(text: str) -> None:
    print(text, flush=True)


CUSTOM_MODE_MAX = 2 ** 32 - 1  # HEARTBEAT.custom_mode is a uint32


def mode_number(name: str) -> int | None:
    """A mode given as a number (custom_mode, as MAVProxy's `mode 4`), or None for a name;
    GcsError (exit 2) for a number that cannot be one."""
    try:
        x = float(name)
    except ValueError:
        return None
    if not (math.isfinite(x) and x == int(x) and 0 <= x <= CUSTOM_MODE_MAX):
        raise GcsError(f"mode: {name} is not a mode number (a custom_mode, 0 to "
                       f"{CUSTOM_MODE_MAX}) nor a name", 2)
    return int(x)


# flying
def cmd_arm(v: Vehicle, a) -> None:
    act.arm(v)
    _say("armed")


def cmd_disarm(v: Vehicle, a) -> None:
    act.disarm(v, a.force)
    _say("disarmed")


def cmd_mode(v: Vehicle, a) -> None:
    number = mode_number(a.name)
    name = v.set_mode(a.name if number is None else number)
    _say(f"mode {name}" + ("" if number is None else f" ({number})"))


def cmd_takeoff(v: Vehicle, a) -> None:
    if act.takeoff(v, a.alt):
        _say("armed")
    _say(f"taking off to {a.alt:g} m")
    if a.wait:
        act.wait_height(v, a.alt, a.wait)
        _say(f"at {act.up_m(v):.2f} m")


def _wait_disarmed(v: Vehicle, a) -> None:
    if a.wait:
        act.wait_disarmed(v, a.wait)
        _say("landed and disarmed")


def cmd_land(v: Vehicle, a) -> None:
    act.land(v)
    _say("landing")
    _wait_disarmed(v, a)


def cmd_rtl(v: Vehicle, a) -> None:
    act.rtl(v)
    _say("returning home")
    _wait_disarmed(v, a)


def cmd_goto(v: Vehicle, a) -> None:
    if a.local:
        n, e, up = a.local
        lat, lon = msn.from_local(n, e, act.site(v))
    else:
        lat, lon, up = a.lat, a.lon, a.alt
        n, e = act.local_target(v, lat, lon)
    act.reposition(v, lat, lon, up)
    at = f"{up:g} m" if up >= 0.0 else f"{-up:g} m depth"
    _say(f"going to N {n:.2f} E {e:.2f} m from the pad at {at} ({lat:.7f}, {lon:.7f})")
    if a.wait:
        act.wait_at(v, n, e, up, a.wait)
        _say("there")


def cmd_dive(v: Vehicle, a) -> None:
    act.reposition(v, None, None, -a.depth)  # here, at the depth: GUIDED dives through
    _say(f"diving to {a.depth:g} m")
    if a.wait:
        act.wait_height(v, -a.depth, a.wait)
        _say(f"at {-act.up_m(v):.2f} m depth")


def cmd_surface(v: Vehicle, a) -> None:
    v.set_mode("SURFACE")
    _say("surfacing")
    if a.wait:
        depth = act.wait_surfaced(v, a.wait)
        _say(f"at the surface, {-act.up_m(v):.2f} m depth (SURFACE holds {depth:g} m)")


def cmd_home(v: Vehicle, a) -> None:
    if a.lat is not None or a.where:
        if a.lat is not None:
            lat, lon = a.lat, a.lon
        elif a.where == ["here"]:
            lat = lon = None
        else:
            lat, lon = msn.from_local(*a.north_east, act.site(v))
        act.set_home(v, lat, lon)
    n, e, lat, lon = act.home_position(v)
    n, e = round(n, 2) + 0.0, round(e, 2) + 0.0  # no -0.00
    _say(f"home N {n:.2f} E {e:.2f} m from the pad's centre ({lat:.7f}, {lon:.7f})")


def cmd_reboot(v: Vehicle, a) -> None:
    act.reboot(v)
    _say("rebooting")
    if a.wait:
        v.last.pop("SYS_STATUS", None)  # the boot's calibration, then ready to arm again
        act.wait_armable(v, a.wait)
        _say("booted, ready to arm")


# status
LINK_LOST_S = 2.0  # watch: no message from the vehicle for this long (heartbeat at 1 Hz)
STATUS_MSGS = ("HEARTBEAT", "ATTITUDE", "VFR_HUD", "SYS_STATUS")  # and the position, if valid


def _where(up_m: float) -> str:
    return f"height {up_m:.2f} m" if up_m >= 0 else f"depth {-up_m:.2f} m"


def _telemetry(v: Vehicle) -> None:
    """Until the status block's messages are in: the position too, unless SYS_STATUS says
    there is no valid one (the vehicle sends none then)."""
    v.wait(lambda: all(k in v.last for k in STATUS_MSGS) and act.position_known(v),
           "telemetry", timeout_s=5.0)


def status_text(v: Vehicle, rotors: int) -> str:
    """The status block; `rotors`: the vehicle's count (Vehicle.rotor_count), motors 1 to n."""
    last = v.last
    hb = last["HEARTBEAT"]
    px4 = f" (PX4 {v.listed_name(hb.custom_mode)})" if v.identity == PX4 else ""
    lines = [f"mode {v.mode_name(hb.custom_mode)}{px4}, {'ARMED' if v.armed else 'disarmed'}"]
    named = v.named
    medium = MEDIUM_NAME.get(named.get("MEDIUM", -1), "?")
    p = act.position(v)
    if p is not None:
        lines.append(f"medium {medium}, {_where(-p.z)}, N {p.x:.2f} E {p.y:.2f} m")
    elif "VFR_HUD" in last:  # no valid position: the vehicle sends none, the height still
        lines.append(f"medium {medium}, {_where(last['VFR_HUD'].alt)}, position not valid")
    floor = floor_m(v)
    lines.append(f"nav {navsource.words(v.named.get(navsource.NAME))}"
                 + ("" if floor is None else f", {floor:.2f} m above the floor"))
    if "ATTITUDE" in last:
        at = last["ATTITUDE"]
        lines.append(f"attitude roll {math.degrees(at.roll):.1f} pitch "
                     f"{math.degrees(at.pitch):.1f} yaw {math.degrees(at.yaw):.1f} deg")
    if "VFR_HUD" in last:
        lines.append(f"speed {last['VFR_HUD'].groundspeed:.2f} m/s, climb "
                     f"{last['VFR_HUD'].climb:.2f} m/s")
    if "SYS_STATUS" in last:
        s = last["SYS_STATUS"]
        lines.append(f"battery {s.voltage_battery / 1000:.2f} V, {s.current_battery / 100:.1f} A")
    wet = named.get("WET")
    if wet is not None:
        flags = [str(i + 1) for i in range(rotors) if wet >> i & 1]
        lines.append(f"wet rotors: {', '.join(flags) or 'none'} (of {rotors})")
    if "MISSION_CURRENT" in last:
        mc = last["MISSION_CURRENT"]
        lines.append("mission: " + act.mission_text(mc.seq, mc.total, mc.mission_state))
    # no message asks for the last STATUSTEXT: only those sent since connecting are known
    lines.append(f"last message: {v.texts[-1]}" if v.texts
                 else "last message: none heard since connecting")
    return "\n".join(lines)


def cmd_status(v: Vehicle, a) -> None:
    _telemetry(v)
    rotors = v.rotor_count()
    v.pump(0.3)
    v.nav_sources()
    _say(status_text(v, rotors))


def cmd_watch(v: Vehicle, a) -> None:
    _telemetry(v)
    rotors = v.rotor_count()
    v.nav_sources()
    end = time.monotonic() + (math.inf if a.seconds is None else a.seconds)  # from the first
    try:
        while True:
            text = status_text(v, rotors)
            quiet = time.monotonic() - v.heard_at
            if quiet > LINK_LOST_S:  # the last block would otherwise look live
                text = f"LINK LOST: nothing from the vehicle for {quiet:.0f} s; as of then:\n" \
                    + text
            if sys.stdout.isatty():
                print("\x1b[H\x1b[2J" + text, flush=True)
            else:
                print(text + "\n", flush=True)
            left = end - time.monotonic()
            if left <= 0.0:
                return
            v.pump(min(a.every, left))
    except KeyboardInterrupt:
        pass


# missions
def cmd_mission(v: Vehicle, a) -> None:
    if a.action == "upload":
        def progress(done: int, total: int) -> None:
            if total >= 20 and (done % 10 == 0 or done == total):
                print(f"\r  sent {done}/{total}", end="" if done < total else "\n",
                      file=sys.stderr, flush=True)
        n = act.upload(v, a.file, progress)
        _say(f"uploaded {n} items from {a.file}")
    elif a.action == "download":
        site, home = act.site(v), act.home_site(v)
        items, _slot = mf.split_home(v.mission_download(), home)
        try:
            text = mf.dumps(items, a.file, site, home)
        except mf.MissionFileError as exc:
            raise GcsError(str(exc), 2) from None
        Path(a.file).write_text(text)
        _say(f"downloaded {len(items)} items to {a.file}")
    elif a.action == "show":
        items, home = mf.split_home(v.mission_download(), act.home_site(v))
        seq0 = 1 if home else 0
        _say(f"{'item':>4} {'seq':>4} command")
        for k, it in enumerate(items):
            name = msn.COMMAND_NAMES.get(it.command, str(it.command))
            pos = ""
            if msn.is_here(it):
                pos = "here"
            elif it.command in msn.POSITIONAL:
                pos = (f"{it.lat_deg:.7f} {it.lon_deg:.7f}" if it.lat_deg or it.lon_deg
                       else "here,") + f" {it.alt_m:g} m"
            _say(f"{k + seq0 + 1:4d} {k + seq0:4d} {name:<20} p1={it.param1:g} "
                 f"p2={it.param2:g} {pos}".rstrip())
        _say(f"{len(items)} items" + (" (after a home slot)" if home else ""))
    elif a.action == "clear":
        v.mission_clear()
        _say("mission cleared")
    elif a.action == "set":
        act.set_current(v, a.seq)
        _say(f"next item: {act.item_text(a.seq)}")
    elif a.action == "start":
        act.start_mission(v)
        _say("mission started")
        if a.wait:
            seen: list[int] = []

            def progress(m) -> None:  # a line per item as the vehicle reaches it
                if m.get_type() == "MISSION_ITEM_REACHED" and m.seq not in seen:
                    seen.append(m.seq)
                    _say(f"  reached item {act.item_text(m.seq)}")
            v.listeners.append(progress)
            try:
                act.wait_mission_end(v, a.wait)
            finally:
                v.listeners.remove(progress)
            _say("mission complete, landed and disarmed")


# parameters
def cmd_param(v: Vehicle, a) -> None:
    import fnmatch

    from gcs import paramfile
    if a.action == "list":
        pattern = (a.name or "*").upper()
        for p in v.params():
            if fnmatch.fnmatchcase(p.name, pattern):
                _say(f"{p.name:<16} {p.value:.7g}")
    elif a.action == "get":
        _say(f"{a.name} {v.param_get(a.name):.7g}")
    elif a.action == "set":
        _say(f"{a.name} {v.param_set(a.name, a.value):.7g}")
    elif a.action == "save":
        values = {p.name: p.value for p in v.params()}
        try:
            Path(a.name).write_text(paramfile.format_for(a.name, values))
        except ParamFileError as exc:
            raise GcsError(str(exc), 2) from None
        _say(f"saved {len(values)} parameters to {a.name}")
    elif a.action == "load":
        try:
            values = paramfile.read(a.name)
        except ParamFileError as exc:
            raise GcsError(str(exc), 2) from None
        known = {p.name: p.value for p in v.params()}
        theirs = values.pop(ROTOR_COUNT, None)  # read-only: the vehicle's own rotor count
        if theirs is not None and ROTOR_COUNT in known and theirs != known[ROTOR_COUNT]:
            _say(f"{ROTOR_COUNT} {theirs:g} in {a.name} is another vehicle's: this one has "
                 f"{known[ROTOR_COUNT]:g} rotors, not set")
        unknown = [k for k in values if k not in known]
        if unknown:
            raise GcsError(f"{a.name}: not parameters of this vehicle: {', '.join(unknown)}", 2)
        out_of_range = paramfile.out_of_range(values)  # every line checked before any is sent
        if out_of_range:
            raise GcsError(f"{a.name}: nothing loaded: {'; '.join(out_of_range)}", 2)
        todo = {k: x for k, x in values.items()
                if not math.isclose(known[k], x, rel_tol=1e-6, abs_tol=1e-7)}
        done: list[str] = []
        for k, x in todo.items():
            try:
                v.param_set(k, x)
            except GcsError as exc:  # the vehicle refused one after all: all or nothing
                for back in reversed(done):
                    v.param_set(back, known[back])
                raise GcsError(f"{a.name}: nothing loaded ({len(done)} set back): {exc}",
                               exc.code) from None
            done.append(k)
        _say(f"loaded {a.name}: {len(todo)} changed, {len(values) - len(todo)} already so")


# logs (no vehicle)
def cmd_log(a) -> None:
    from gcs import tlogview
    if not Path(a.tlog).is_file():
        raise GcsError(f"{a.tlog}: no such file", 2)
    try:
        flight = tlogview.read(a.tlog)
    except (OSError, ValueError) as exc:
        raise GcsError(f"{a.tlog}: {exc}" if isinstance(exc, OSError) else str(exc), 2) \
            from None
    if a.action == "summary":
        _say(tlogview.summary(flight))
        return
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        raise GcsError('log plot needs matplotlib: pip install -e ".[plot]"', 2) from None
    # not TLOG.png: hauv-sitl's own plot of the run (from the truth) is called that
    out = a.output or str(Path(a.tlog).with_name(Path(a.tlog).stem + "-gcs.png"))
    try:
        tlogview.plot(flight, out, f"{Path(a.tlog).name}: the ground station's view")
    except ValueError as exc:  # matplotlib: a format it cannot write
        raise GcsError(f"{out}: {exc}", 2) from None
    _say(out)
