"""docs/mavlink.md: every MAVLink message and command the autopilot answers and sends.

Made from the tables the code itself uses where it has them (autopilot.link.telemetry's
STREAMS, ALIASES, ON_REQUEST and STATELESS, missions' and extnav's MESSAGE_IDS, ftp's
REQUESTABLE, signing's READ_ONLY and READ_COMMANDS, the declared rates in params/, sim.dvl's
RATE_MODES, hauv.ports). The dispatchers (GcsLink._dispatch, GcsLink._link_command,
commands.command, SimLink._dispatch) are if-chains, not tables: their messages and commands
are listed here by hand, with what each does, and tests/test_docs_mavlink.py checks the lists
against the code's names.
"""

from __future__ import annotations

from pymavlink.dialects.v20 import development as mavlink

import params
from autopilot.link import compmeta, extnav, ftp, missions, signing, telemetry
from hauv import ports
from sim import dvl
from sitl.docmd import GENERATED, cell, number

# GcsLink._dispatch: message -> what the autopilot does with it (missions' and extnav's come
# from their MESSAGE_IDS)
RECEIVED = {
    "HEARTBEAT": "from a ground station (MAV_TYPE_GCS; signed, under signing): the link is "
                 "alive (the FS_GCS_* failsafe counts from the last one)",
    "COMMAND_LONG": "a command (below); answered with COMMAND_ACK, a refusal's reason as "
                    "STATUSTEXT",
    "COMMAND_INT": "a command (below) with x, y in degE7 (global frames) or local m x 1e4",
    "PARAM_REQUEST_LIST": "every parameter as PARAM_VALUE, in declaration order",
    "PARAM_REQUEST_READ": "one PARAM_VALUE, by name or index (PARAM_ERROR if none)",
    "PARAM_SET": "checked against its declaration: taken (PARAM_VALUE, and the same value's "
                 "other names) or refused (PARAM_ERROR and STATUSTEXT with the reason)",
    "FILE_TRANSFER_PROTOCOL": "MAVLink FTP, read-only: the component metadata files",
    "REQUEST_DATA_STREAM": "MAV_DATA_STREAM_ALL only: every stream at req_message_rate, or "
                           "back to its default",
    "TIMESYNC": "a request (tc1 0): answered with the vehicle's time (the sim clock, ns)",
    "SET_MODE": "a mode by custom_mode; answered with COMMAND_ACK for command 11, as "
                "ArduPilot does",
    "MANUAL_CONTROL": "a joystick: x, y, z, r as pitch, roll, throttle, yaw in the pilot "
                      "modes",
    "SET_POSITION_TARGET_LOCAL_NED": "a GUIDED setpoint: position and/or velocity, NED "
                                     "from home",
    "SET_POSITION_TARGET_GLOBAL_INT": "a GUIDED setpoint: latitude, longitude, altitude",
}
MISSION_NOTE = ("the mission protocol (upload, download, clear, set current; mission_type 0); "
                "a MISSION_ITEM_INT with current 2 is a GUIDED go-to, ArduPilot's way")
EXTNAV_NOTE = ("external navigation from a companion of this vehicle (its own system id): "
               "fused as the EV_* parameters say")

# commands.command and GcsLink._link_command: MAV_CMD_* -> what it does
COMMANDS = {
    "MAV_CMD_COMPONENT_ARM_DISARM": "param1 1 arm (after the pre-arm checks), 0 disarm "
                                    "(in flight only with param2 21196)",
    "MAV_CMD_DO_SET_MODE": "param1 with MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, param2 the custom "
                           "mode (px4: main mode, param3 sub mode)",
    "MAV_CMD_NAV_TAKEOFF": "GUIDED and up to param7 m above the surface (px4: AMSL; NaN: "
                           "TKOFF_ALT_M)",
    "MAV_CMD_NAV_LAND": "LAND where it is",
    "MAV_CMD_NAV_RETURN_TO_LAUNCH": "RTL: home, then land",
    "MAV_CMD_MISSION_START": "AUTO: fly the mission",
    "MAV_CMD_DO_CHANGE_SPEED": "param1 0 or 1 (horizontal), param2 the speed, m/s",
    "MAV_CMD_DO_REPOSITION": "GUIDED: go to param5, param6 (lat, lon), param7 altitude",
    "MAV_CMD_DO_SET_HOME": "param1 1 here, else param5, param6 (lat, lon): where RTL lands",
    "MAV_CMD_RUN_PREARM_CHECKS": "the pre-arm checks, each failure as STATUSTEXT `PreArm: ...`",
    "MAV_CMD_REQUEST_MESSAGE": "param1 a message id: sent once (below: on request)",
    "MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES": "AUTOPILOT_VERSION",
    "MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN": "param1 1, disarmed: the autopilot boots again, "
                                         "keeping its parameters and mission",
    "MAV_CMD_DO_SET_MISSION_CURRENT": "param1 the item (wire seq) to fly next",
    "MAV_CMD_SET_MESSAGE_INTERVAL": "param1 a stream's message id, param2 its interval, us "
                                    "(0 default, -1 off)",
    "MAV_CMD_DO_SET_STANDARD_MODE": "param1 a MAV_STANDARD_MODE: the mode that is it in the "
                                    "current medium",
}

# messages the link sends other than the streams and what is requested, and when
EVENTS = {
    "HEARTBEAT": "1 Hz of wall time (whatever the sim's pace), and at once on an arm, "
                 "disarm, mode change or failsafe",
    "CURRENT_MODE": "at once with that HEARTBEAT",
    "MISSION_CURRENT": "at once on a new item, mission or mission state",
    "MISSION_ITEM_REACHED": "at once, each item reached",
    "NAMED_VALUE_INT": "`MEDIUM` and `WET` at once when a rotor wets or dries",
    "HOME_POSITION": "at once after DO_SET_HOME",
    "SYS_STATUS": "with the heartbeat while the simulator is lost (no ticks, no streams)",
    "STATUSTEXT": "news and refusals (severity INFO to ERROR); long texts in chunks",
}
REPLIES = {
    "COMMAND_ACK": "to COMMAND_LONG, COMMAND_INT and SET_MODE",
    "MISSION_ACK": "to a mission upload, clear or GUIDED item",
    "MISSION_COUNT": "to MISSION_REQUEST_LIST",
    "MISSION_ITEM_INT": "to MISSION_REQUEST_INT and MISSION_REQUEST, each item",
    "MISSION_REQUEST_INT": "during an upload, each item it wants next",
    "PARAM_VALUE": "to PARAM_REQUEST_LIST, PARAM_REQUEST_READ and a PARAM_SET taken",
    "PARAM_ERROR": "to a PARAM_REQUEST_READ or PARAM_SET refused",
    "TIMESYNC": "to a TIMESYNC request",
    "FILE_TRANSFER_PROTOCOL": "to MAVLink FTP requests",
}

# SimLink._dispatch (the autopilot's side of the sim link), and sim.hil (the sim's)
SIM_TAKEN = {
    "HIL_SENSOR": "the frame: one tick on its time_usec, answered with HIL_ACTUATOR_CONTROLS",
    "HIL_GPS": "the GPS fix",
    "DEBUG_FLOAT_ARRAY": "the `ESC` array only (array_id 1): rotor speeds and currents",
    "HIL_STATE_QUATERNION": "only with `hauv-autopilot --ground-truth` (tests)",
}


def msg_name(mid: int) -> str:
    """A message id's name in the dialect the link speaks (COMPONENT_METADATA: compmeta's)."""
    if mid == compmeta.MSG_ID:
        return compmeta.ComponentMetadataMessage.msgname
    return mavlink.mavlink_map[mid].msgname


def cmd_name(cmd: int) -> str:
    return mavlink.enums["MAV_CMD"][cmd].name


def _rate(name: str) -> str:
    d = params.load("vehicle")[name]
    return f"{name} (default {number(d.value)} Hz)"


def _sim_sent() -> list[tuple[str, str, str]]:
    """(message, rate, what) the simulator sends, as sim/hil.py says."""
    from sim.cli import parser as sim_parser
    defaults = {a.dest: a.default for a in sim_parser()._actions}
    loop = params.load("autopilot")["LOOP_RATE_HZ"].value
    modes = ", ".join(f"{number(hz)} Hz below {number(below)} m" for below, hz in
                      dvl.RATE_MODES[:-1]) + f", {number(dvl.RATE_MODES[-1][1])} Hz above"
    return [
        ("HIL_SENSOR", f"every frame: `hauv-sim --rate` (default {number(defaults['rate'])} "
                       f"Hz; the autopilot's LOOP_RATE_HZ {loop})",
         "IMU (m/s^2, rad/s, FRD), magnetometer (gauss), absolute pressure (hPa), pressure "
         "altitude, temperature: the frame the autopilot ticks on"),
        ("HIL_GPS", _rate("gps_rate_hz"), "the fix; under water NO_FIX"),
        ("HIL_STATE_QUATERNION", f"`hauv-sim --truth-rate` (default "
                                 f"{number(defaults['truth_rate'])} Hz)",
         "ground truth, for tests and debugging (read only with the autopilot's ground-truth "
         "option)"),
        ("DEBUG_FLOAT_ARRAY", _rate("esc_telemetry_hz"),
         "`ESC` (array_id 1): each rotor's speed (rad/s) and current (A), bus voltage and "
         "current; `ROTOR_TRU` (array_id 2) with the truth: thrust, wet fraction, hub depth"),
        ("BATTERY_STATUS", _rate("battery_telemetry_hz"),
         "cell voltages, current, consumed, remaining"),
        ("ODOMETRY", f"with dvl_enabled, per bottom-locked report: {modes} (the A50's "
                     f"modes), {number(dvl.SEARCH_HZ)} Hz searching",
         "the DVL's velocity over the floor, body FRD, and its covariance and quality"),
        ("DISTANCE_SENSOR", "with dvl_enabled, with each ODOMETRY",
         "the DVL's altitude above the floor, cm"),
        ("GPS_INPUT", "with usbl_enabled: " + _rate("usbl_rate_hz"),
         "the acoustic (USBL) fix: latitude, longitude, horizontal accuracy"),
    ]


def _table(rows: list[tuple[str, ...]], header: tuple[str, ...]) -> list[str]:
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(cell(x) for x in row) + " |" for row in rows]
    return out


def mavlink_page() -> str:
    streams = telemetry.STREAMS
    alias_of: dict[int, list[int]] = {}
    for mid, main in telemetry.ALIASES.items():
        alias_of.setdefault(main, []).append(mid)
    stream_rows = []
    for mid, (hz, _) in streams.items():
        name = msg_name(mid)
        with_ = [msg_name(a) for a in alias_of.get(mid, [])]
        stream_rows.append((f"`{name}`" + "".join(f", `{w}`" for w in with_), number(hz)))
    requestable = ({mavlink.MAVLINK_MSG_ID_HEARTBEAT, mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION,
                    mavlink.MAVLINK_MSG_ID_AVAILABLE_MODES} | set(telemetry.ON_REQUEST)
                   | set(ftp.REQUESTABLE))
    req_rows = [(f"`{msg_name(m)}`", f"{m}",
                 "yes" if m in telemetry.STATELESS or m not in telemetry.ON_REQUEST else "")
                for m in sorted(requestable)]
    received = [(f"`{k}`", v) for k, v in RECEIVED.items()]
    received += [(f"`{msg_name(m)}`", MISSION_NOTE)
                 for m in sorted(missions.MESSAGE_IDS, key=msg_name)]
    received += [(f"`{msg_name(m)}`", EXTNAV_NOTE)
                 for m in sorted(extnav.MESSAGE_IDS, key=msg_name)]
    unsigned = sorted(msg_name(m) for m in signing.READ_ONLY)
    out = ["# MAVLink reference", "", GENERATED, "",
           "The autopilot (`hauv-autopilot`) speaks MAVLink 2 on two links: to ground stations "
           "and APIs (the development dialect), and to the simulator (`hauv-sim`, PX4's HIL "
           "messages of the common dialect) in lockstep. Instance N's ports (hauv/ports.py): "
           f"ground stations udp {ports.GCS_BASE} + {ports.STRIDE} N, the API (MAVSDK) "
           f"{ports.API_BASE} + N, the simulator {ports.SIM_BASE} + {ports.STRIDE} N.",
           "", "## Ground-station link", "",
           "### Streams", "",
           "Sent to every ground station heard (and each `--out`), on the sim clock, each "
           "at its own phase; names after the first go with it at its rate. "
           "`MAV_CMD_SET_MESSAGE_INTERVAL` changes one by any of its messages' ids, "
           "`REQUEST_DATA_STREAM` (MAV_DATA_STREAM_ALL) all of them.", ""]
    out += _table(stream_rows, ("Message", "Default rate (Hz)"))
    out += ["", "### Sent on events", ""]
    out += _table([(f"`{k}`", v) for k, v in EVENTS.items()], ("Message", "When"))
    out += ["", "### Sent on request", "",
            "`MAV_CMD_REQUEST_MESSAGE` with param1 the message id sends it once to the one "
            "who asked; the others are refused as UNSUPPORTED. *Before sensor data*: "
            "answered before the first frame from the simulator (the rest are then "
            "TEMPORARILY_REJECTED).", ""]
    out += _table(req_rows, ("Message", "Id", "Before sensor data"))
    out += ["", "### Replies", ""]
    out += _table([(f"`{k}`", v) for k, v in REPLIES.items()], ("Message", "To"))
    out += ["", "### Messages it answers", "",
            "Messages addressed to this vehicle (target system 0 or its own, component 0 or "
            "1); any other is ignored.", ""]
    out += _table(received, ("Message", "What the autopilot does"))
    out += ["", "### Commands", "",
            "In COMMAND_LONG or COMMAND_INT; each is answered with COMMAND_ACK (ACCEPTED, "
            "DENIED with the reason as STATUSTEXT, TEMPORARILY_REJECTED before sensor data); "
            "any other command is UNSUPPORTED.", ""]
    out += _table([(f"`{k}`", f"{getattr(mavlink, k)}", v) for k, v in COMMANDS.items()],
                  ("Command", "Id", "What it does"))
    out += ["", "### Signing", "",
            "With `--signing-key FILE` the autopilot signs what it sends and refuses unsigned "
            "or badly signed messages that would change something. Taken unsigned: "
            + ", ".join(f"`{n}`" for n in unsigned) + "; of the commands, "
            + ", ".join(f"`{cmd_name(c)}`" for c in sorted(signing.READ_COMMANDS)) + "."]
    sim_rows = [(f"`{m}`", r, w) for m, r, w in _sim_sent()]
    out += ["", "## Simulator link", "",
            "One datagram per frame from `hauv-sim` to `hauv-autopilot`; the autopilot runs "
            "one tick on the frame's time_usec and answers with one HIL_ACTUATOR_CONTROLS; "
            "in lockstep the sim waits for it.", "",
            "### From the simulator", ""]
    out += _table(sim_rows, ("Message", "Rate", "What"))
    taken = [(f"`{m}`", w) for m, w in SIM_TAKEN.items()]
    taken += [(f"`{msg_name(m)}`", "external navigation, as from a companion")
              for m in sorted(extnav.MESSAGE_IDS, key=msg_name)]
    out += ["", "### What the autopilot takes of it", ""]
    out += _table(taken, ("Message", "What the autopilot does"))
    out += ["", "### To the simulator", ""]
    out += _table([("`HIL_ACTUATOR_CONTROLS`", "every frame, the answer to its HIL_SENSOR",
                    "controls[0..n-1]: each rotor's speed command as a fraction of its rotor "
                    "type's full scale (the naviator's "
                    f"{number(params.load('vehicle')['omega_max_air_rad_s'].value)} rad/s), "
                    "taken only while mode "
                    "has MAV_MODE_FLAG_SAFETY_ARMED")], ("Message", "Rate", "What"))
    return "\n".join(out).rstrip() + "\n"
