"""The suite's shared set-up. Markers (declared in pyproject.toml): `sitl` for tests that start
the SITL's processes over loopback sockets, `clients` for those that drive MAVProxy or MAVSDK;
`pytest -m "not sitl"` runs the in-process tests alone. Helpers shared by several test modules
live in tests/helpers/, never in a test module."""

from __future__ import annotations

import pytest

pytest_plugins = ["pytester"]  # the plugin's own tests run pytest in pytest

HEAVY = ("sitl", "clients")


def heavy(item: pytest.Item) -> bool:
    """A flight: marked sitl or clients, or given a SITL by the hauv_sitl fixture (whose
    plugin marks it only after this hook has sorted)."""
    return (any(item.get_closest_marker(m) for m in HEAVY)
            or "hauv_sitl" in getattr(item, "fixturenames", ()))


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """The flights first, the quick tests after them (a stable sort, the same on every
    xdist worker): under `-n` the workers end together, the short tests filling in behind
    the long ones instead of a long flight starting last on one worker while the other idles."""
    items.sort(key=lambda item: not heavy(item))
