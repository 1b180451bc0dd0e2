"""The suite's shared set-up. Markers (declared in pyproject.toml): `sitl` for tests that start
the SITL's processes over loopback sockets, `clients` for those that drive MAVProxy or MAVSDK;
`pytest -m "not sitl"` runs the in-process tests alone. Helpers shared by several test modules
live in tests/helpers/, never in a test module."""

from __future__ import annotations

import compileall
import contextlib
import importlib
import importlib.util
import os
import shutil
import sys
import tempfile

import pytest

pytest_plugins = ["pytester"]  # the plugin's own tests run pytest in pytest

HEAVY = ("sitl", "clients")
PACKAGES = ("params", "hauv", "sim", "autopilot", "gcs", "sitl", "missions", "vehicles",
            "tests/helpers")  # what the workers and the SITL's processes import from the tree
SEED_IMPORTS = ("autopilot.cli", "autopilot.loop", "sim.cli", "sim.simulator", "sitl.cli",
                "sitl.harness", "gcs.cli", "tests.helpers.sitlproc")  # what they import
_PYC: dict[str, str | None] = {}  # the bytecode folder made for this session, and what it replaced


def pytest_configure(config: pytest.Config) -> None:
    """Where bytecode is not to be written (PYTHONDONTWRITEBYTECODE, -B) and no pycache
    prefix is set, every xdist worker and every process a test starts (hauv-autopilot,
    hauv-sim, hauv-sitl, hauv-gcs, MAVProxy) would compile the project's sources again. The
    controller (not a worker) makes a pycache prefix of the session's own in the temp folder,
    copies in the installed bytecode of the libraries those processes load, compiles the
    project's packages into it once, and hands it on through the environment; they write what
    else they compile there. The source tree is left untouched (no __pycache__ in it), and
    the folder is removed when the session ends."""
    if hasattr(config, "workerinput") or not sys.dont_write_bytecode or sys.pycache_prefix:
        return
    for name in SEED_IMPORTS:  # the libraries they load, from their own installed bytecode
        with contextlib.suppress(ImportError):
            importlib.import_module(name)
    prefix = tempfile.mkdtemp(prefix="hauv-sitl-tests-pyc-")
    _PYC.update(prefix=prefix, dont_write=os.environ.get("PYTHONDONTWRITEBYTECODE"))
    sys.pycache_prefix, sys.dont_write_bytecode = prefix, False
    for module in list(sys.modules.values()):  # copied, so that no worker compiles them again
        src, cached = getattr(module, "__file__", None), getattr(module, "__cached__", None)
        if src and cached and os.path.isfile(cached) and not cached.startswith(prefix):
            with contextlib.suppress(OSError, ValueError):
                dst = importlib.util.cache_from_source(src)
                os.makedirs(os.path.dirname(dst), exist_ok=True)
                shutil.copyfile(cached, dst)
    os.environ["PYTHONPYCACHEPREFIX"] = prefix
    os.environ.pop("PYTHONDONTWRITEBYTECODE", None)
    for name in PACKAGES:
        if (folder := config.rootpath / name).is_dir():
            compileall.compile_dir(folder, quiet=2)


def pytest_unconfigure(config: pytest.Config) -> None:
    if "prefix" not in _PYC:
        return
    prefix = _PYC.pop("prefix")
    os.environ.pop("PYTHONPYCACHEPREFIX", None)
    if (dont_write := _PYC.pop("dont_write")) is not None:
        os.environ["PYTHONDONTWRITEBYTECODE"] = dont_write
    sys.pycache_prefix, sys.dont_write_bytecode = None, True
    shutil.rmtree(prefix, ignore_errors=True)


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
