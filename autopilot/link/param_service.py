"""The MAVLink parameter protocol on the GCS link: list, read by name or index, and set.

Every value goes out as REAL32. A set goes to the autopilot's one parameter table, which puts it
in force at once everywhere, and is kept in the state dir; or it is refused with the reason. The
echoed PARAM_VALUE carries the value in force either way (a new value to every ground station, a
refusal to its sender only), as PX4 and ArduPilot answer. A refusal, and a read or set of a name
we do not have, is also answered with PARAM_ERROR (DOES_NOT_EXIST, VALUE_OUT_OF_RANGE, or
PERMISSION_DENIED for an unsigned write to a signing vehicle), so a client can tell at once;
for a refused set the error comes before the echo.
"""

from __future__ import annotations

import math
from collections.abc import Callable

from pymavlink.dialects.v20 import development as mavlink

from autopilot.paramtable import ParamTable
from autopilot.statedir import StateDir

Send = Callable[..., None]  # (message, to=address or None for every ground station)
Say = Callable[[str, int], None]  # (text, severity): a STATUSTEXT


def param_name(raw: str | bytes) -> str:
    """A param_id (16 chars, NUL-padded when shorter) as text."""
    if isinstance(raw, bytes):
        raw = raw.decode("ascii", "replace")
    return raw.split("\0", 1)[0]


class ParamService:
    def __init__(self, table: ParamTable, state: StateDir | None, send: Send, say: Say) -> None:
        self.table, self.state = table, state
        self._send, self._say = send, say

    def value_message(self, i: int):
        """PARAM_VALUE of the parameter at index i."""
        name = self.table.names[i]
        return mavlink.MAVLink_param_value_message(
            name.encode(), self.table.value(name), mavlink.MAV_PARAM_TYPE_REAL32,
            len(self.table), i)

    def error(self, m, name: str, index: int, error: int, addr) -> None:
        """PARAM_ERROR to the sender of m (its system and component as the target)."""
        self._send(mavlink.MAVLink_param_error_message(
            m.get_srcSystem(), m.get_srcComponent(), name.encode()[:16], index, error), to=addr)

    def in_force(self, m, addr, error: int = mavlink.MAV_PARAM_ERROR_PERMISSION_DENIED) -> None:
        """PARAM_ERROR, then the value in force, to the sender of a refused set m. The error
        first: MAVSDK resends a set at once on a PARAM_VALUE that differs from it, and the
        resend's own error, arriving after the first had ended the set, failed the next read
        of the same name."""
        name = param_name(m.param_id)
        if name in self.table.decls:
            i = self.table.index(name)
            self.error(m, name, i, error, addr)
            self._send(self.value_message(i), to=addr)
        else:
            self.error(m, name, -1, mavlink.MAV_PARAM_ERROR_DOES_NOT_EXIST, addr)

    def on_request_list(self, addr) -> None:
        for i in range(len(self.table)):
            self._send(self.value_message(i), to=addr)

    def on_request_read(self, m, addr) -> None:
        name = param_name(m.param_id)
        i = m.param_index if m.param_index >= 0 else (
            self.table.index(name) if name in self.table.decls else -1)
        if 0 <= i < len(self.table):
            self._send(self.value_message(i), to=addr)
        else:
            self._say(f"Param: no {name or m.param_index}", mavlink.MAV_SEVERITY_WARNING)
            self.error(m, name, m.param_index, mavlink.MAV_PARAM_ERROR_DOES_NOT_EXIST, addr)

    def on_set(self, m, addr) -> None:
        name, value = param_name(m.param_id), m.param_value
        if math.isfinite(value):
            value = float(f"{value:.7g}")  # REAL32 on the wire: 0.12 arrives as 0.1199999973
        ok, why = self.table.set(name, value)
        if ok:
            if self.state is not None:
                try:
                    self.state.save_params(self.table.changed())
                except OSError as exc:
                    self._say(f"Param: {name} set, not saved: {exc.strerror}",
                              mavlink.MAV_SEVERITY_ERROR)
            self._send(self.value_message(self.table.index(name)), to=None)
            return
        self._say(f"Param refused: {why}", mavlink.MAV_SEVERITY_WARNING)
        self.in_force(m, addr, mavlink.MAV_PARAM_ERROR_VALUE_OUT_OF_RANGE)
