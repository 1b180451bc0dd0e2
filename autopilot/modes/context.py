"""What a behaviour sees of the vehicle's commander (ModeContext), and what it may ask of it
(Handover). A behaviour reads the context and never writes it: a mode done with its job returns
a Handover with its last Nav, and the commander switches. Pure.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, Protocol

from autopilot.modes.auto import MissionRunner
from autopilot.modes.leg import LegParams
from autopilot.modes.nav import Nav, PilotInput
from hauv import mission as m


class ModeContext(Protocol):
    """The commander, as the behaviours see it (autopilot.commander.Commander is one)."""

    @property
    def v(self) -> Mapping[str, Any]:
        """The parameter values in force."""
        ...

    @property
    def site(self) -> m.Site: ...

    @property
    def leg_params(self) -> Callable[[], LegParams]:
        """The legs' parameters in force, whenever called."""
        ...

    @property
    def home_ne_m(self) -> tuple[float, float]:
        """Where RTL lands: north, east (m) from the local origin (the pad, unless moved)."""
        ...

    @property
    def guided_target(self) -> tuple[float, float, float] | None:
        """GUIDED's target from a ground station (north m, east m, height m; NaN: here)."""
        ...

    @property
    def speed_max_m_s(self) -> float | None:
        """The horizontal speed limit a ground station set (None: VEL_MAX_M_S)."""
        ...

    @property
    def fs_mode(self) -> str | None:
        """The mode the last failsafe switched to, while it flies on."""
        ...

    @property
    def dive_depth_m(self) -> float: ...

    @property
    def breach_alt_m(self) -> float: ...

    def sticks(self, now_s: float) -> PilotInput:
        """The pilot's sticks at sim time now_s (centred once too old)."""
        ...

    def say(self, text: str, severity: int = ...) -> None:
        """Tell the ground station and the log."""
        ...

    def mission_runner(self) -> MissionRunner:
        """AUTO's runner for the current mission, resumed where AUTO left it."""
        ...


@dataclass(frozen=True, slots=True)
class Handover:
    """A behaviour done with its job: fly nav this tick, then switch to mode (reason: said
    with the switch). hold_height_m: the height the new mode holds (None: where it is);
    failsafe: the failsafe in force goes on in the new mode."""

    nav: Nav
    mode: str
    reason: str
    hold_height_m: float | None = None
    failsafe: bool = False
