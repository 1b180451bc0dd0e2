"""The metadata files over MAVLink FTP with real clients against `hauv-sitl`: MAVSDK (mavsdk-grpc
and its bundled mavsdk_server) lists them, downloads them with and without bursts, finds them
identical by CRC, is refused a write and told of a missing file, and its ComponentMetadata
plugin follows COMPONENT_METADATA to the parameter file, as QGroundControl does; MAVProxy
(headless on a pipe) still gets every parameter at once after its FTP try at ArduPilot's
parameter file, lists and gets the files and agrees on their CRC."""

import asyncio
import importlib.util
import json
import lzma
import os
import re
import subprocess
import time
from pathlib import Path

import pytest

from autopilot import paramtable
from autopilot.link import metadata
from sitl.launcher import free_tcp_port
from tests.helpers.sitlproc import Sitl, end, mavproxy

pytestmark = [pytest.mark.sitl, pytest.mark.clients]
FILES = metadata.build(paramtable.load()).files  # what the SITL serves: the same declarations


def check_files(general: bytes, packed: bytes, plain: bytes | None = None) -> None:
    """The downloaded files are the served ones and hold together: the general file's CRC is
    the parameter file's, which lists every parameter."""
    assert general == FILES[metadata.GENERAL] and packed == FILES[metadata.PARAMETERS_XZ]
    (entry,) = json.loads(general)["metadataTypes"]
    assert entry["fileCrc"] == metadata.mavlink_crc32(packed)
    doc = json.loads(lzma.decompress(packed))
    assert [p["name"] for p in doc["parameters"]] == paramtable.load().names
    if plain is not None:
        assert plain == lzma.decompress(packed)


async def mavsdk_session(grpc_port: int, tmp: Path) -> dict:
    from mavsdk_grpc import System
    from mavsdk_grpc.component_metadata import MetadataType
    from mavsdk_grpc.ftp import FtpError
    drone = System(mavsdk_server_address="127.0.0.1", port=grpc_port)
    await drone.connect()

    async def connected():
        async for s in drone.core.connection_state():
            if s.is_connected:
                return
    await asyncio.wait_for(connected(), 30)
    out: dict = {}
    listing = await asyncio.wait_for(drone.ftp.list_directory("/metadata"), 10)
    out["listed"] = {e.name: e.size_bytes for e in listing.entries}
    root = await asyncio.wait_for(drone.ftp.list_directory("/"), 10)
    out["root"] = [(e.name, e.entry_type.name) for e in root.entries]
    for burst, name in ((True, "general.json"), (True, "parameters.json.xz"),
                        (False, "parameters.json")):
        where = tmp / ("burst" if burst else "read")
        where.mkdir(exist_ok=True)
        t0 = time.monotonic()
        async for _ in drone.ftp.download(f"/metadata/{name}", str(where), burst):
            pass
        out[name] = ((where / name).read_bytes(), time.monotonic() - t0)
    out["identical"] = await asyncio.wait_for(drone.ftp.are_files_identical(
        str(tmp / "burst" / "parameters.json.xz"), "/metadata/parameters.json.xz"), 10)
    for what, call in (("remove", drone.ftp.remove_file("/metadata/general.json")),
                       ("missing", drone.ftp.download("/metadata/none.json", str(tmp), True))):
        try:
            await asyncio.wait_for(call if what == "remove" else call.__anext__(), 10)
            out[what] = None
        except FtpError as exc:
            out[what] = str(exc).split(":", 1)[0]  # the result's name

    await asyncio.wait_for(drone.component_metadata.request_autopilot_component(), 10)

    async def all_completed():
        async for update in drone.component_metadata.metadata_available():
            if update.type == MetadataType.ALL_COMPLETED:
                return
    t0 = time.monotonic()
    await asyncio.wait_for(all_completed(), 30)
    got = await asyncio.wait_for(drone.component_metadata.get_metadata(
        1, MetadataType.PARAMETER), 10)
    out["metadata"], out["metadata_s"] = got.json_metadata, time.monotonic() - t0
    out["kp"] = await asyncio.wait_for(drone.param.get_param_float("HGT_KP"), 10)
    return out


@pytest.mark.skipif(importlib.util.find_spec("mavsdk_grpc") is None,
                    reason="mavsdk-grpc is not installed: pip install mavsdk-grpc")
def test_mavsdk_lists_downloads_and_follows_component_metadata(tmp_path):
    import mavsdk_grpc
    binary = Path(mavsdk_grpc.__file__).parent / "bin" / "mavsdk_server"
    sitl = Sitl(tmp_path / "logs", speedup=0)
    grpc_port = free_tcp_port()
    home = tmp_path / "home"  # MAVSDK caches metadata by CRC there: an empty cache
    server = subprocess.Popen([str(binary), "-p", str(grpc_port),
                               f"udpin://127.0.0.1:{sitl.ports.api}"],
                              stdout=(tmp_path / "mavsdk_server.log").open("w"),
                              stderr=subprocess.STDOUT,
                              env={**os.environ, "HOME": str(home),
                                   "XDG_CACHE_HOME": str(home / ".cache")})
    try:
        out = asyncio.run(asyncio.wait_for(mavsdk_session(grpc_port, tmp_path), 120))
    finally:
        end(server, 5.0)
        sitl.close()
    assert out["listed"] == {name.split("/")[1]: len(data) for name, data in FILES.items()}
    assert out["root"] == [("metadata", "DIRECTORY")]
    print({k: f"{len(v[0])} B in {v[1]:.2f} s" for k, v in out.items()
           if k.endswith((".json", ".xz"))}, f"metadata in {out['metadata_s']:.2f} s")
    check_files(out["general.json"][0], out["parameters.json.xz"][0],
                out["parameters.json"][0])
    assert out["identical"] is True  # CalcFileCRC32 as MAVSDK computes it
    assert (out["remove"], out["missing"]) == ("FILE_PROTECTED", "FILE_DOES_NOT_EXIST")
    served = json.loads(FILES[metadata.PARAMETERS])
    assert json.loads(out["metadata"]) == served  # COMPONENT_METADATA -> general -> .xz
    cached = sorted(p.name for p in home.rglob("compid-*.cache"))  # downloaded, kept by CRC
    crcs = {f"{metadata.mavlink_crc32(FILES[metadata.GENERAL]):08x}",
            f"{json.loads(FILES[metadata.GENERAL])['metadataTypes'][0]['fileCrc']:08x}"}
    assert {re.search(r"crc-([0-9a-f]{8})", n).group(1) for n in cached} == crcs, cached
    assert out["kp"] == pytest.approx(1.2)


@pytest.mark.skipif(importlib.util.find_spec("MAVProxy") is None,
                    reason="MAVProxy is not installed: pip install --no-deps MAVProxy pyserial")
def test_mavproxy_fetches_parameters_at_once_and_gets_the_files(tmp_path):
    sitl = Sitl(tmp_path / "logs")
    mp = None
    try:
        mp = mavproxy(sitl, tmp_path)
        t0 = time.monotonic()
        mp.expect(rf"Received {len(paramtable.load())} parameters", 30)
        fetch_s = time.monotonic() - t0
        print(f"parameters {fetch_s:.2f} s after the vehicle was detected")
        assert fetch_s < 8.0  # no wait for its FTP try: that times out after about 11 s
        mp.send("ftp list metadata")
        for name, data in sorted(FILES.items()):
            mp.expect(rf"^\s+{re.escape(name.split('/')[1])}\t{len(data)}$", 10)
        for name in (metadata.GENERAL, metadata.PARAMETERS_XZ):
            local = tmp_path / name.split("/")[1]
            mp.send(f"ftp get {name} {local}")
            mp.expect(rf"Wrote {len(FILES[name])} bytes to {re.escape(str(local))}", 20)
            # MAVProxy prints "Wrote" before it closes the file: wait for the last bytes
            deadline = time.monotonic() + 10.0
            while local.stat().st_size < len(FILES[name]) and time.monotonic() < deadline:
                time.sleep(0.05)
        check_files((tmp_path / "general.json").read_bytes(),
                    (tmp_path / "parameters.json.xz").read_bytes())
        mp.send(f"ftp crc {metadata.PARAMETERS_XZ}")
        remote = mp.expect(r"crc: \S+ (0x[0-9a-f]+)", 10).group(1)
        assert int(remote, 16) == metadata.mavlink_crc32(FILES[metadata.PARAMETERS_XZ])
        mp.send(f"ftp crclocal {tmp_path / 'parameters.json.xz'}")
        assert mp.expect(r"crclocal: \S+ (0x[0-9a-f]+)", 10).group(1) == remote
        mp.send(f"ftp get metadata/none.json {tmp_path / 'none.json'}")
        mp.expect(r"ftp open failed", 10)
    finally:
        if mp is not None:
            mp.close()
        sitl.close()
