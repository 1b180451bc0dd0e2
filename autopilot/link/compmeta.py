"""COMPONENT_METADATA (message 397), which the installed pymavlink's dialects lack: a message
class in pymavlink's own shape, packed and framed by pymavlink like any other.

common.xml's definition: time_boot_ms (uint32, ms), file_crc (uint32: MAVLink CRC32 of the
general metadata file), uri (char[100]: where the general file is, mftp:// for MAVLink FTP).
108 bytes on the wire, CRC_EXTRA 182 (what pymavlink's generator makes of that definition;
tests/test_component_metadata.py checks it against pymavlink.generator.mavparse).
"""

from __future__ import annotations

import struct

from pymavlink.dialects.v20 import development as mavlink

MSG_ID = 397
URI_LEN = 100


class ComponentMetadataMessage(mavlink.MAVLink_message):
    """COMPONENT_METADATA: the general metadata file's URI and CRC."""

    id = MSG_ID
    msgname = "COMPONENT_METADATA"
    fieldnames = ["time_boot_ms", "file_crc", "uri"]
    ordered_fieldnames = ["time_boot_ms", "file_crc", "uri"]
    fieldtypes = ["uint32_t", "uint32_t", "char"]
    fielddisplays_by_name: dict[str, str] = {}
    fieldenums_by_name: dict[str, str] = {}
    fieldunits_by_name: dict[str, str] = {"time_boot_ms": "ms"}
    native_format = bytearray(b"<IIc")
    orders = [0, 1, 2]
    lengths = [1, 1, 1]
    array_lengths = [0, 0, URI_LEN]
    crc_extra = 182
    unpacker = struct.Struct("<II100s")
    instance_field = None
    instance_offset = -1

    def __init__(self, time_boot_ms: int, file_crc: int, uri: bytes) -> None:
        mavlink.MAVLink_message.__init__(self, MSG_ID, self.msgname)
        self._fieldnames = self.fieldnames
        self._instance_field = self.instance_field
        self._instance_offset = self.instance_offset
        self.time_boot_ms = time_boot_ms
        self.file_crc = file_crc
        self._uri_raw = uri
        self.uri = uri.split(b"\x00", 1)[0].decode("ascii", errors="replace")

    def pack(self, mav, force_mavlink1: bool = False) -> bytes:
        return self._pack(mav, self.crc_extra, self.unpacker.pack(
            self.time_boot_ms, self.file_crc, self._uri_raw), force_mavlink1=force_mavlink1)
