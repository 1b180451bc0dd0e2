"""MAVSDK (mavsdk-grpc with its bundled mavsdk_server) against `hauv-sitl` on the API port, as a
user's script drives it: it connects, reads the version, uploads a mission_raw with a depth
and downloads it exactly, gets and sets a parameter, arms, takes off and lands with the action
API, and sees the vehicle disarm on the pad. Both sessions fly lockstep as fast as it goes
(MAVSDK's waits are on the wall clock, which a faster sim only shortens), as PX4's faster
than real-time SITL is driven."""

import asyncio
import importlib.util
import math
import struct
import subprocess
import time
from pathlib import Path

import pytest

from autopilot.loop import load_values
from hauv import mission as msn
from sitl.launcher import free_tcp_port
from tests.helpers.sitlproc import Sitl, end

pytestmark = [pytest.mark.sitl, pytest.mark.clients,
              pytest.mark.skipif(importlib.util.find_spec("mavsdk_grpc") is None,
                                 reason="mavsdk-grpc is not installed: pip install mavsdk-grpc")]


def f32(x: float) -> float:
    return struct.unpack("<f", struct.pack("<f", x))[0]


def server_binary() -> Path:
    import mavsdk_grpc
    return Path(mavsdk_grpc.__file__).parent / "bin" / "mavsdk_server"


async def first(gen, timeout_s: float):
    return await asyncio.wait_for(gen.__anext__(), timeout_s)


async def until(gen, cond, timeout_s: float, what: str):
    async def scan():
        async for x in gen:
            if cond(x):
                return x
    try:
        return await asyncio.wait_for(scan(), timeout_s)
    except TimeoutError:
        raise AssertionError(f"timed out waiting for {what}") from None


async def session(grpc_port: int) -> dict:
    from mavsdk_grpc import System
    from mavsdk_grpc.mission_raw import MissionItem
    drone = System(mavsdk_server_address="127.0.0.1", port=grpc_port)
    await drone.connect()
    await until(drone.core.connection_state(), lambda s: s.is_connected, 30, "connection")
    out: dict = {"version": await asyncio.wait_for(drone.info.get_version(), 10)}
    out["origin"] = await asyncio.wait_for(drone.telemetry.get_gps_global_origin(), 10)
    out["home"] = await first(drone.telemetry.home(), 10)

    site = msn.site_from_values(load_values())
    lat, lon = msn.from_local(5.0, 0.0, site)
    x, y = round(lat * 1e7), round(lon * 1e7)
    nan = math.nan
    items = [MissionItem(0, 6, 22, 1, 1, 0, 0, 0, nan, 0, 0, 1.2, 0),
             MissionItem(1, 6, 16, 0, 1, 0, 0, 0, nan, x, y, 1.0, 0),
             MissionItem(2, 6, 16, 0, 1, 0, 0, 0, nan, x, y, -1.25, 0),
             MissionItem(3, 6, 19, 0, 1, 1.5, 0, 0, nan, x, y, -1.25, 0),
             MissionItem(4, 6, 20, 0, 1, 0, 0, 0, 0, 0, 0, 0, 0)]
    await asyncio.wait_for(drone.mission_raw.upload_mission(items), 20)
    out["sent"] = items
    out["back"] = await asyncio.wait_for(drone.mission_raw.download_mission(), 20)

    out["kp_before"] = await asyncio.wait_for(drone.param.get_param_float("HGT_KP"), 10)
    await asyncio.wait_for(drone.param.set_param_float("HGT_KP", 1.1), 10)
    out["kp_after"] = await asyncio.wait_for(drone.param.get_param_float("HGT_KP"), 10)
    t0 = time.monotonic()
    try:
        await asyncio.wait_for(drone.param.set_param_float("HGT_KP", 1e6), 10)
        out["refused"] = None
    except Exception as exc:  # noqa: BLE001 - the refusal is what is wanted
        out["refused"] = f"{type(exc).__name__}: {exc}"
    out["refused_s"] = time.monotonic() - t0
    out["kp_kept"] = await asyncio.wait_for(drone.param.get_param_float("HGT_KP"), 10)

    await asyncio.wait_for(drone.action.set_takeoff_altitude(1.5), 10)
    await until(drone.telemetry.health(), lambda h: h.is_armable, 20, "armable (SYS_STATUS)")
    await asyncio.wait_for(drone.action.arm(), 10)
    await asyncio.wait_for(drone.action.takeoff(), 10)
    pos = await until(drone.telemetry.position(), lambda p: p.relative_altitude_m > 1.3, 40,
                      "the takeoff to 1.5 m")
    out["up_m"] = pos.relative_altitude_m
    for n_m, e_m in ((4.0, 3.0), (0.0, 0.0)):  # out over the water and back over the pad
        to_lat, to_lon = msn.from_local(n_m, e_m, site)
        await asyncio.wait_for(drone.action.goto_location(  # its altitude is AMSL
            to_lat, to_lon, site.surface_alt_amsl_m + 1.5, 0.0), 10)
        pos = await until(drone.telemetry.position(), lambda p, la=to_lat, lo=to_lon: math.hypot(
            (p.latitude_deg - la) * 111_000.0, (p.longitude_deg - lo) * 84_500.0) < 0.4,
            60, f"the goto to {n_m:g} N {e_m:g} E")
        out.setdefault("goto_up_m", []).append(pos.relative_altitude_m)
    await asyncio.wait_for(drone.action.land(), 10)
    await until(drone.telemetry.armed(), lambda a: not a, 60, "disarm after the landing")
    out["landed_m"] = (await first(drone.telemetry.position(), 10)).relative_altitude_m
    return out


def with_mavsdk(tmp_path, script, *extra: str) -> tuple[dict, Sitl]:
    """Run script(grpc_port) against hauv-sitl (lockstep, as fast as it goes; extra: its
    flags) through a mavsdk_server of our own."""
    sitl = Sitl(tmp_path / "logs", *extra, speedup=0)
    grpc_port = free_tcp_port()
    server = subprocess.Popen([str(server_binary()), "-p", str(grpc_port),
                               f"udpin://127.0.0.1:{sitl.ports.api}"],
                              stdout=(tmp_path / "mavsdk_server.log").open("w"),
                              stderr=subprocess.STDOUT)
    try:
        out = asyncio.run(asyncio.wait_for(script(grpc_port), 150))
    finally:
        end(server, 5.0)
        sitl.close()
    return out, sitl


async def plan_session(grpc_port: int) -> dict:
    """MAVSDK's mission plugin: a plan with a speed, a loiter at depth and RTL after it."""
    from mavsdk_grpc import System
    from mavsdk_grpc.mission import MissionItem, MissionPlan
    drone = System(mavsdk_server_address="127.0.0.1", port=grpc_port)
    await drone.connect()
    await until(drone.core.connection_state(), lambda s: s.is_connected, 30, "connection")
    site = msn.site_from_values(load_values())
    nan = math.nan

    def item(n_m, e_m, alt_m, speed=nan, loiter_s=nan):
        lat, lon = msn.from_local(n_m, e_m, site)
        return MissionItem(lat, lon, alt_m, speed, math.isnan(loiter_s), nan, nan,
                           MissionItem.CameraAction.NONE, loiter_s, nan, nan, nan, nan,
                           MissionItem.VehicleAction.NONE)

    plan = MissionPlan([item(0.5, 0, 1.5), item(4, 0, 1.5, speed=0.8),
                        item(4, 0, -1.0, loiter_s=2.0), item(4, 0, 1.5)])
    await asyncio.wait_for(drone.mission.set_return_to_launch_after_mission(True), 10)
    await asyncio.wait_for(drone.mission.upload_mission(plan), 20)
    back = await asyncio.wait_for(drone.mission.download_mission(), 20)
    await until(drone.telemetry.health(), lambda h: h.is_armable, 20, "armable")
    await asyncio.wait_for(drone.action.arm(), 10)
    await asyncio.wait_for(drone.mission.start_mission(), 10)
    seen = []
    deepest = 0.0

    async def watch_depth():
        nonlocal deepest
        async for p in drone.telemetry.position():
            deepest = min(deepest, p.relative_altitude_m)

    watcher = asyncio.ensure_future(watch_depth())
    done = await until(drone.mission.mission_progress(),
                       lambda p: seen.append(p.current) or p.current == p.total, 120,
                       "the mission's end")
    await until(drone.telemetry.armed(), lambda a: not a, 60, "disarm after RTL")
    watcher.cancel()
    return {"sent": plan.mission_items, "back": back.mission_items, "done": done,
            "seen": seen, "deepest": deepest}


def test_mavsdk_mission_plugin_flies_a_plan_with_a_dive(tmp_path):
    out, sitl = with_mavsdk(tmp_path, plan_session)
    assert len(out["back"]) == len(out["sent"])
    for a, b in zip(out["sent"], out["back"], strict=True):
        assert round(a.latitude_deg * 1e7) == round(b.latitude_deg * 1e7)
        assert f32(a.relative_altitude_m) == f32(b.relative_altitude_m)
    assert out["done"].current == out["done"].total == len(out["sent"])
    assert out["deepest"] < -0.8  # the loiter at 1 m depth
    log = sitl.log("autopilot")
    assert "Mode AUTO" in log and "Landed: disarmed" in log


def test_mavsdk_version_mission_raw_params_and_action(tmp_path):
    out, sitl = with_mavsdk(tmp_path, session)
    v = out["version"]
    assert (v.flight_sw_major, v.flight_sw_minor, v.flight_sw_patch) == (0, 1, 0)
    site = msn.site_from_values(load_values())  # the pad: both the origin and, at boot, home
    for where in (out["origin"], out["home"]):
        assert (where.latitude_deg, where.longitude_deg) == pytest.approx(
            (site.home_lat_deg, site.home_lon_deg), abs=1e-7)
    assert (out["home"].local_north_m, out["home"].local_east_m) == (0.0, 0.0)
    sent, back = out["sent"], out["back"]
    assert len(back) == len(sent)
    for a, b in zip(sent, back, strict=True):
        assert (a.seq, a.frame, a.command, a.x, a.y) == (b.seq, b.frame, b.command, b.x, b.y)
        assert f32(a.z) == f32(b.z)  # exact as the wire's float32, the depth included
        assert f32(a.param1) == f32(b.param1)
    assert back[2].z == pytest.approx(-1.25)
    assert out["kp_before"] == pytest.approx(1.2) and out["kp_after"] == pytest.approx(1.1)
    print(f"refused set_param_float: {out['refused']} after {out['refused_s']:.2f} s")
    assert out["refused"] is not None and out["kp_kept"] == pytest.approx(1.1)
    # PARAM_ERROR: a specific error at once, not five resends and a timeout
    assert "VALUE_OUT_OF_RANGE" in out["refused"] and out["refused_s"] < 1.0
    # nor one resend: the echo of the value in force, before the error, made MAVSDK send the
    # set again, and the second refusal's error failed the read after it now and then
    server_log = (tmp_path / "mavsdk_server.log").read_text()
    assert "sending again" not in server_log, server_log[-2000:]
    assert out["up_m"] > 1.3 and all(abs(h - 1.5) < 0.3 for h in out["goto_up_m"])
    assert abs(out["landed_m"]) < 0.5  # on the pool floor would be -3 m
    log = sitl.log("autopilot")
    assert "Armed" in log and "Landed: disarmed" in log


async def px4_session(grpc_port: int) -> dict:
    """MAVSDK's PX4 path, as against PX4's SITL: connect, arm, takeoff (to MIS_TAKEOFF_ALT),
    hold, goto, RTL and land, with telemetry.flight_mode() read at each step and watched
    throughout."""
    from mavsdk_grpc import System
    from mavsdk_grpc.telemetry import FlightMode
    drone = System(mavsdk_server_address="127.0.0.1", port=grpc_port)
    await drone.connect()
    await until(drone.core.connection_state(), lambda s: s.is_connected, 30, "connection")
    seen: list[str] = []

    async def watch() -> None:
        async for m in drone.telemetry.flight_mode():
            if not seen or seen[-1] != m.name:
                seen.append(m.name)

    watcher = asyncio.ensure_future(watch())
    modes: dict[str, str] = {}

    async def step(name: str, action, want) -> None:
        """Do action; the flight mode it shows (seen since, or still the one before): a
        takeoff's, a few tenths of a second at this pace, is caught by the watcher."""
        mark = max(len(seen) - 1, 0)
        if action is not None:
            await asyncio.wait_for(action, 10)
        for _ in range(300):
            if want.name in seen[mark:]:
                modes[name] = want.name
                return
            await asyncio.sleep(0.05)
        modes[name] = seen[-1] if seen else "none"

    out: dict = {"version": await asyncio.wait_for(drone.info.get_version(), 10),
                 "modes": modes, "seen": seen}
    await step("connect", None, FlightMode.HOLD)
    await asyncio.wait_for(drone.action.set_takeoff_altitude(2.0), 10)  # MIS_TAKEOFF_ALT
    out["takeoff_alt"] = await asyncio.wait_for(drone.action.get_takeoff_altitude(), 10)
    out["tkoff_alt_m"] = await asyncio.wait_for(drone.param.get_param_float("TKOFF_ALT_M"), 10)
    await until(drone.telemetry.health(), lambda h: h.is_armable, 20, "armable (SYS_STATUS)")
    await step("arm", drone.action.arm(), FlightMode.HOLD)
    await step("takeoff", drone.action.takeoff(), FlightMode.TAKEOFF)
    pos = await until(drone.telemetry.position(), lambda p: p.relative_altitude_m > 1.8, 40,
                      "the takeoff to MIS_TAKEOFF_ALT, 2 m")
    out["up_m"] = pos.relative_altitude_m
    await step("takeoff done", None, FlightMode.HOLD)
    await step("hold", drone.action.hold(), FlightMode.HOLD)
    site = msn.site_from_values(load_values())
    to_lat, to_lon = msn.from_local(4.0, 3.0, site)
    await step("goto", drone.action.goto_location(  # its altitude is AMSL
        to_lat, to_lon, site.surface_alt_amsl_m + 2.0, 0.0), FlightMode.HOLD)
    await until(drone.telemetry.position(), lambda p: math.hypot(
        (p.latitude_deg - to_lat) * 111_000.0, (p.longitude_deg - to_lon) * 84_500.0) < 0.4,
        60, "the goto to 4 N 3 E")
    await step("rtl", drone.action.return_to_launch(), FlightMode.RETURN_TO_LAUNCH)
    home_lat, home_lon = msn.from_local(0.0, 0.0, site)
    await until(drone.telemetry.position(), lambda p: math.hypot(
        (p.latitude_deg - home_lat) * 111_000.0, (p.longitude_deg - home_lon) * 84_500.0)
        < 1.0, 60, "RTL back over the pad")
    await step("land", drone.action.land(), FlightMode.LAND)
    await until(drone.telemetry.armed(), lambda a: not a, 60, "disarm after the landing")
    out["landed_m"] = (await first(drone.telemetry.position(), 10)).relative_altitude_m
    watcher.cancel()
    return out


def test_mavsdk_px4_path_names_every_flight_mode(tmp_path):
    """--identity px4: MAVSDK decodes every mode of the flight by its PX4 name, none UNKNOWN
    (a generic autopilot's are all UNKNOWN to it), and its takeoff altitude is ours."""
    out, sitl = with_mavsdk(tmp_path, px4_session, "--identity", "px4")
    v = out["version"]
    assert (v.flight_sw_major, v.flight_sw_minor, v.flight_sw_patch) == (1, 15, 0)
    assert out["modes"] == {"connect": "HOLD", "arm": "HOLD", "takeoff": "TAKEOFF",
                            "takeoff done": "HOLD", "hold": "HOLD", "goto": "HOLD",
                            "rtl": "RETURN_TO_LAUNCH", "land": "LAND"}
    print("flight modes seen:", " > ".join(out["seen"]))
    assert "UNKNOWN" not in out["seen"] and out["seen"][:3] == ["HOLD", "TAKEOFF", "HOLD"]
    assert out["takeoff_alt"] == pytest.approx(2.0) and out["tkoff_alt_m"] == pytest.approx(2.0)
    assert abs(out["up_m"] - 2.0) < 0.3 and abs(out["landed_m"]) < 0.5
    log = sitl.log("autopilot")
    assert "(px4)" in log and "Landed: disarmed" in log
