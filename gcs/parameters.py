"""The parameter protocol, as a ground station speaks it to one vehicle (a connected
gcs.client.Vehicle, `v`): the whole list (missing indices asked for again), one read, one set
with its echo and the vehicle's reason for a refusal."""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass

from pymavlink.dialects.v20 import development as mav

from gcs.errors import GcsError


@dataclass
class Param:
    name: str
    value: float
    index: int


def param_error_name(error: int) -> str:
    e = mav.enums["MAV_PARAM_ERROR"]
    return e[error].name if error in e else str(error)


class Parameters:
    """The parameters of the vehicle `v` (gcs.client.Vehicle), read and set over its link;
    the list's missing entries are looked for every `poll_s` (s)."""

    def __init__(self, v, poll_s: float) -> None:
        self.v, self.poll_s = v, poll_s

    def all(self, progress: Callable[[int, int], None] | None = None) -> list[Param]:
        """Every parameter (missing indices asked for again, as MAVProxy does)."""
        got: dict[int, Param] = {}
        count = [0]
        heard = [-math.inf]  # when the last PARAM_VALUE came (monotonic s)
        asked, asks = [-math.inf], [0]  # when they were last asked for, and how often

        def take(m) -> None:
            if m.get_type() == "PARAM_VALUE" and 0 <= m.param_index < 65535:
                got[m.param_index] = Param(m.param_id, m.param_value, m.param_index)
                count[0] = m.param_count
                if heard[0] == -math.inf and asks[0] == 1:  # the list's first answer
                    self.v.round_trip(time.monotonic() - asked[0])
                heard[0] = time.monotonic()
                if progress:
                    progress(len(got), m.param_count)

        def ask() -> None:
            now = time.monotonic()
            if now - max(heard[0], asked[0]) < self.v.resend_s:
                return  # asked, or still coming: ask again (for what is missing) on a pause
            asked[0] = now
            asks[0] += 1
            missing = [i for i in range(count[0]) if i not in got]
            if not got or len(missing) > 20:
                self.v.conn.mav.param_request_list_send(*self.v.ids)
            else:
                for i in missing:
                    self.v.conn.mav.param_request_read_send(*self.v.ids, b"", i)

        self.v.listeners.append(take)
        try:
            self.v.wait(lambda: count[0] > 0 and len(got) == count[0], "the parameter list",
                        each=ask, every_s=self.poll_s)
        finally:
            self.v.listeners.remove(take)
        return [got[i] for i in range(count[0])]

    def get(self, name: str) -> float:
        """GcsError (exit 2) if the vehicle says it has no such parameter (PARAM_ERROR, or
        its STATUSTEXT from a vehicle without PARAM_ERROR)."""
        self.v.last.pop("PARAM_VALUE", None)
        self.v.last.pop("PARAM_ERROR", None)
        seen = len(self.v.texts)
        unknown = f"Param: no {name}"
        self.v.wait(lambda: self._param_answer(name) or unknown in self.v.texts[seen:],
                    f"parameter {name}",
                    each=lambda: self.v.conn.mav.param_request_read_send(
                        *self.v.ids, name.encode(), -1))
        if "PARAM_VALUE" not in self.v.last or self.v.last["PARAM_VALUE"].param_id != name:
            raise GcsError(f"no parameter {name}", 2)
        return self.v.last["PARAM_VALUE"].param_value

    def _param_answer(self, name: str) -> bool:
        """A PARAM_VALUE or PARAM_ERROR of `name` has come (PARAM_VALUE last, if both)."""
        value, error = self.v.last.get("PARAM_VALUE"), self.v.last.get("PARAM_ERROR")
        return (value is not None and value.param_id == name) or (
            error is not None and error.param_id == name)

    def set(self, name: str, value: float) -> float:
        """Set and wait for the echo; GcsError with the vehicle's reason if it was refused
        (exit 2 for a name it does not have)."""
        seen = len(self.v.texts)
        self.v.last.pop("PARAM_VALUE", None)
        self.v.last.pop("PARAM_ERROR", None)
        self.v.wait(lambda: self._param_answer(name), f"the echo of {name}",
                    each=lambda: self.v.conn.mav.param_set_send(*self.v.ids, name.encode(), value,
                                                                mav.MAV_PARAM_TYPE_REAL32))
        held = self.v.last.get("PARAM_VALUE")
        if held is not None and held.param_id == name and math.isclose(
                held.param_value, value, rel_tol=1e-6, abs_tol=1e-7):
            return held.param_value
        self.v.pump(0.1)  # a refusal: the reason, PARAM_ERROR and the value in force, in turn
        why = [t for t in self.v.texts[seen:] if "Param" in t or "Signing" in t]
        reason = f": {why[-1]}" if why else ""
        error = self.v.last.get("PARAM_ERROR")
        kind = (f": {param_error_name(error.error)}" if error is not None
                and error.param_id == name else "")
        if error is not None and error.param_id == name and \
                error.error == mav.MAV_PARAM_ERROR_DOES_NOT_EXIST:
            raise GcsError(f"no parameter {name}{kind}", 2)
        held = self.v.last.get("PARAM_VALUE")
        still = (f" (still {held.param_value:g})" if held is not None and held.param_id == name
                 else "")
        raise GcsError(f"{name} refused{still}{kind}{reason}")
