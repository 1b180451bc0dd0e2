"""The component metadata files (autopilot.link.metadata) and COMPONENT_METADATA: the parameter
file lists exactly what the parameter service serves, in its order, each with the type its
PARAM_VALUE has, a description and the declared range and default; the general file's CRC is
the parameter file's and COMPONENT_METADATA's the general file's (MAVLink's CRC32); the message
is framed as pymavlink's generator frames common.xml's; the link answers REQUEST_MESSAGE 397
and advertises MAVLink FTP; `python -m autopilot.link.metadata` prints the served file."""

import json
import lzma
import socket
import subprocess
import sys
import zlib

import pytest
from pymavlink.dialects.v20 import development as dev
from pymavlink.generator import mavparse

from autopilot import paramtable
from autopilot.link import compmeta, ftp, metadata
from autopilot.link.gcs_link import GcsLink
from autopilot.link.param_service import ParamService
from autopilot.loop import Autopilot, load_values
from tests.helpers.gcsclient import exchange

QGC_TYPES = {"Uint8", "Int8", "Uint16", "Int16", "Uint32", "Int32", "Float"}  # as PARAM_VALUE
QGC_KEYS = {  # FactMetaData::createFromJsonObject's keys and the JSON type each must have
    "name": str, "type": str, "shortDesc": str, "longDesc": str, "units": str,
    "decimalPlaces": int, "min": (int, float), "max": (int, float), "default": (int, float),
    "group": str, "increment": (int, float)}


def reference_crc32(data: bytes) -> int:
    """MAVLink's CRC32 bit by bit (https://mavlink.io/en/guide/crc.html): reflected
    polynomial 0xEDB88320, started at 0, no final inversion."""
    crc = 0
    for byte in data:
        crc ^= byte
        for _ in range(8):
            crc = (crc >> 1) ^ (0xEDB88320 if crc & 1 else 0)
    return crc


def parameters(files: metadata.MetadataFiles) -> list[dict]:
    return json.loads(files.files[metadata.PARAMETERS])["parameters"]


def test_mavlink_crc32_is_the_spec_s_and_not_zlib_s():
    for data in (b"", b"123456789", bytes(range(256)) * 3, "é…".encode()):
        assert metadata.mavlink_crc32(data) == reference_crc32(data)
    assert zlib.crc32(b"123456789") == 0xCBF43926  # the standard CRC-32's check value
    assert metadata.mavlink_crc32(b"123456789") == 0x2DFD2D88  # MAVLink's: 0 in, no xor out


@pytest.mark.parametrize("vehicle", ["naviator", "flatquad"])
def test_the_parameter_file_is_what_the_parameter_service_serves(vehicle):
    table = paramtable.load(vehicle=paramtable.load_vehicle(vehicle))
    doc = json.loads(metadata.build(table).files[metadata.PARAMETERS])
    assert doc["version"] == 1  # QGC's CompInfoParam checks 1
    entries = doc["parameters"]
    assert [e["name"] for e in entries] == table.names  # every one, PARAM_VALUE's order
    sent = []
    service = ParamService(table, None, lambda m, to=None: sent.append(m), lambda *_: None)
    service.on_request_list(None)
    assert [m.param_id for m in sent] == table.names
    assert {m.param_type for m in sent} == {dev.MAV_PARAM_TYPE_REAL32}
    assert {e["type"] for e in entries} == {"Float"}  # what QGC reads a REAL32 as
    for e in entries:
        d = table.declaration(e["name"])
        assert (e["min"], e["max"], e["group"]) == (d.min, d.max, d.group)
        assert e["units"] == d.unit if d.unit != "1" else "units" not in e
        assert e["decimalPlaces"] == 0 if d.is_int else 2 <= e["decimalPlaces"] <= 6
        assert e.get("increment") == (1 if d.is_int else None)
        assert "values" not in e and "bitmask" not in e  # the declarations have none
    rotors = next(e for e in entries if e["name"] == paramtable.ROTOR_COUNT)
    assert rotors["default"] == table.vehicle.n_rotors == (4 if vehicle == "flatquad" else 8)


def test_at_least_90_percent_carry_a_description_and_a_range():
    entries = parameters(metadata.build(paramtable.load()))
    described = [e for e in entries if e.get("shortDesc") and "min" in e and "max" in e
                 and e["min"] < e["max"]]
    print(f"{len(described)} of {len(entries)} with a description and a range")
    assert len(described) >= 0.9 * len(entries)
    assert all(len(e["shortDesc"]) <= metadata.SHORT_MAX + 1 for e in entries)
    long = [e for e in entries if "longDesc" in e]
    assert long and all(e["longDesc"] != e["shortDesc"] for e in long)


def test_qgc_reads_every_entry():
    """The checks of FactMetaData::createFromJsonObject: each key of the JSON type it wants,
    a known type, and a default inside [min, max] (setRawDefaultValue refuses one outside)."""
    for e in parameters(metadata.build(paramtable.load())):
        assert {"name", "type"} <= set(e) <= set(QGC_KEYS), e
        for k, v in e.items():
            assert isinstance(v, QGC_KEYS[k]) and not isinstance(v, bool), (e["name"], k)
        assert e["type"] in QGC_TYPES
        assert e["min"] <= e["default"] <= e["max"], e["name"]


def test_defaults_are_the_vehicle_s_never_a_value_set_since(tmp_path):
    table = paramtable.load()
    assert table.set("HGT_KP", 1.25)[0]  # in force now; the default is still the declared
    hgt = next(e for e in parameters(metadata.build(table)) if e["name"] == "HGT_KP")
    assert hgt["default"] == paramtable.load().declaration("HGT_KP").value == 1.2
    own = tmp_path / "stiff.yaml"
    own.write_text("base: naviator\nautopilot: {HGT_KP: 1.5}\n")
    table = paramtable.load({"CLIMB_KP": 3.5}, vehicle=paramtable.load_vehicle(str(own)))
    by_name = {e["name"]: e for e in parameters(metadata.build(table))}
    assert by_name["HGT_KP"]["default"] == 1.5  # the vehicle file's autopilot block
    assert by_name["CLIMB_KP"]["default"] == 3.0  # a --params file's value is no default


def test_the_general_file_names_the_parameter_file_by_its_crc():
    files = metadata.build(paramtable.load())
    general = json.loads(files.files[metadata.GENERAL])
    assert general["version"] == 1
    (entry,) = general["metadataTypes"]
    assert entry["type"] == metadata.COMP_METADATA_TYPE_PARAMETER == 1
    assert entry["uri"] == "mftp://metadata/parameters.json.xz"
    packed = files.files[metadata.PARAMETERS_XZ]
    assert entry["fileCrc"] == metadata.mavlink_crc32(packed) == reference_crc32(packed)
    assert lzma.decompress(packed) == files.files[metadata.PARAMETERS]  # the same file
    assert files.general_uri == "mftp://metadata/general.json"
    assert files.general_crc == reference_crc32(files.files[metadata.GENERAL])
    assert metadata.build(paramtable.load()) == files  # the same bytes every start


def test_component_metadata_is_framed_as_pymavlink_frames_common_xml_s(tmp_path, monkeypatch):
    xml = tmp_path / "component_metadata.xml"
    xml.write_text(
        '<?xml version="1.0"?><mavlink><version>3</version><dialect>0</dialect><messages>'
        '<message id="397" name="COMPONENT_METADATA"><description>d</description>'
        '<field type="uint32_t" name="time_boot_ms" units="ms">t</field>'
        '<field type="uint32_t" name="file_crc">c</field>'
        '<field type="char[100]" name="uri">u</field></message></messages></mavlink>')
    (spec,) = mavparse.MAVXML(str(xml), wire_protocol_version="2.0").message
    cls = compmeta.ComponentMetadataMessage
    assert (cls.crc_extra, cls.unpacker.size) == (spec.crc_extra, spec.wire_length) == (182, 108)
    assert cls.fieldnames == [f.name for f in spec.ordered_fields]
    server = ftp.FtpServer(paramtable.load())
    (msg,) = server.request(397)
    assert server.request(395) == []  # COMPONENT_INFORMATION: not offered
    frame = msg.pack(dev.MAVLink(None, 1, 1))
    monkeypatch.setitem(dev.mavlink_map, 397, cls)  # our receiver knows 397 as QGC does
    back = dev.MAVLink(None, 255, 190).decode(bytearray(frame))
    general = server.metadata.files[metadata.GENERAL]
    assert back.get_msgId() == 397 and back.uri == "mftp://metadata/general.json"
    assert back.file_crc == metadata.mavlink_crc32(general) == reference_crc32(general)


def test_the_link_answers_request_message_397_and_advertises_ftp(monkeypatch):
    gcs = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    gcs.bind(("127.0.0.1", 0))
    ap = Autopilot(load_values())
    lk = GcsLink(ap, [gcs.getsockname()])
    monkeypatch.setitem(dev.mavlink_map, 397, compmeta.ComponentMetadataMessage)
    try:
        g = dev.MAVLink(None, 255, 190)
        got = exchange(lk, gcs, g.command_long_encode(
            1, 1, dev.MAV_CMD_REQUEST_MESSAGE, 0, 397, 0, 0, 0, 0, 0, 0).pack(g))
        ack = next(m for m in got if m.get_type() == "COMMAND_ACK")
        meta = next(m for m in got if m.get_msgId() == 397)
        assert ack.result == dev.MAV_RESULT_ACCEPTED
        assert meta.file_crc == lk.ftp.metadata.general_crc
        got = exchange(lk, gcs, g.command_long_encode(
            1, 1, dev.MAV_CMD_REQUEST_MESSAGE, 0, dev.MAVLINK_MSG_ID_AUTOPILOT_VERSION,
            0, 0, 0, 0, 0, 0).pack(g))
        version = next(m for m in got if m.get_type() == "AUTOPILOT_VERSION")
        assert version.capabilities & dev.MAV_PROTOCOL_CAPABILITY_FTP
    finally:
        lk.close()
        gcs.close()


def test_python_m_metadata_prints_the_served_file(tmp_path):
    def run(*args: str) -> subprocess.CompletedProcess:
        return subprocess.run([sys.executable, "-m", "autopilot.link.metadata", *args],
                              capture_output=True, timeout=60)
    files = metadata.build(paramtable.load())
    out = run()
    assert out.returncode == 0 and out.stdout == files.files[metadata.PARAMETERS]
    assert run("--general").stdout == files.files[metadata.GENERAL]
    quad = json.loads(run("--vehicle", "flatquad").stdout)["parameters"]
    assert next(e for e in quad if e["name"] == "CA_ROTOR_COUNT")["default"] == 4
    bad = run("--vehicle", str(tmp_path / "missing.yaml"))
    assert bad.returncode == 2 and len(bad.stderr.decode().strip().splitlines()) == 1
