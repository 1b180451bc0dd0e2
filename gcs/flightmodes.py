"""A vehicle's flight modes as a ground station sees them (a connected gcs.client.Vehicle,
`v`): its AVAILABLE_MODES by name, asked for once; names of custom_mode numbers (ours under
PX4's identity); a switch by name or number, confirmed by the heartbeat."""

from __future__ import annotations

from pymavlink.dialects.v20 import development as mav

from gcs.errors import GcsError
from hauv import modes


def _mode_key(name: str) -> str:
    """A mode name as it is matched: upper case, a space as an underscore (PX4's "Depth
    Hold" is our DEPTH_HOLD)."""
    return name.strip().upper().replace(" ", "_")


class Modes:
    """The modes of the vehicle `v` (gcs.client.Vehicle); AVAILABLE_MODES is asked for again
    no sooner than every `floor_s` (s)."""

    def __init__(self, v, floor_s: float) -> None:
        self.v, self.floor_s = v, floor_s
        self._modes: dict[str, int] | None = None

    def listed(self) -> dict[str, int]:
        """Mode name -> custom_mode, from AVAILABLE_MODES (asked for once)."""
        if self._modes is None:
            got: dict[int, tuple[str, int]] = {}
            total = [0]

            def take(m) -> None:
                if m.get_type() == "AVAILABLE_MODES":
                    got[m.mode_index] = (m.mode_name, m.custom_mode)
                    total[0] = m.number_modes

            self.v.listeners.append(take)
            try:
                self.v.command(mav.MAV_CMD_REQUEST_MESSAGE, mav.MAVLINK_MSG_ID_AVAILABLE_MODES,
                               0)
                self.v.wait(lambda: total[0] > 0 and len(got) >= total[0], "AVAILABLE_MODES",
                            each=self.v.again(lambda: self.v.conn.mav.command_long_send(
                                *self.v.ids, mav.MAV_CMD_REQUEST_MESSAGE, 0,
                                mav.MAVLINK_MSG_ID_AVAILABLE_MODES, 0, 0, 0, 0, 0, 0)),
                            every_s=max(self.floor_s, self.v.resend_s))
            finally:
                self.v.listeners.remove(take)
            self._modes = {name: number for name, number in got.values()}
        return self._modes

    def name(self, number: int) -> str:
        """The mode of a custom_mode: ours (the registry's name) for a vehicle presenting
        PX4's identity, else the vehicle's AVAILABLE_MODES name."""
        if self.v.identity == modes.PX4 and (f := modes.decode(number, modes.PX4)) is not None:
            return f.mode
        return self.listed_name(number)

    def listed_name(self, number: int) -> str:
        """The vehicle's AVAILABLE_MODES name of a custom_mode (PX4's, under px4)."""
        names = {n: name for name, n in self.listed().items()}
        return names.get(number, f"Mode({number})")

    def set(self, mode: str | int) -> str:
        """Switch to a mode by name (any case; a space as an underscore) or by custom_mode
        number (MAVProxy's `mode 4`), either one of the vehicle's AVAILABLE_MODES (GcsError
        exit 2 listing them) or, under px4, one of ours by the registry's name; returns its
        name (ours under px4)."""
        listed = self.listed()
        px4 = self.v.identity == modes.PX4
        number: int | None = None
        if isinstance(mode, int):
            number = mode if mode in listed.values() else None
        else:
            key = _mode_key(mode)
            number = next((n for k, n in listed.items() if _mode_key(k) == key), None)
            if number is None and px4 and key in modes.BY_NAME:
                number = modes.custom_mode(modes.BY_NAME[key], modes.PX4)
        if number is None:
            listed_s = ", ".join(f"{k} ({n})" for k, n in listed.items())
            raise GcsError(f"no mode {mode!r}; modes: {listed_s}", 2)
        name = self.name(number)
        if px4:  # PX4's DO_SET_MODE: the main mode in param2, the sub mode in param3
            self.v.command(mav.MAV_CMD_DO_SET_MODE, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
                           *modes.px4_main_sub(number))
        else:
            self.v.command(mav.MAV_CMD_DO_SET_MODE, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
                           number)
        self.v.wait(lambda: self.v.last["HEARTBEAT"].custom_mode == number, f"mode {name}",
                    timeout_s=3.0)
        return name
