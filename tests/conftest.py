"""The suite's shared set-up. Markers (declared in pyproject.toml): `sitl` for tests that start
the SITL's processes over loopback sockets, `clients` for those that drive MAVProxy or MAVSDK;
`pytest -m "not sitl"` runs the in-process tests alone. Helpers shared by several test modules
live in tests/helpers/, never in a test module."""

pytest_plugins = ["pytester"]  # the plugin's own tests run pytest in pytest
