"""The pytest plugin installed with hauv-sitl (entry point `pytest11`): the `hauv_sitl` fixture.

A test that names `hauv_sitl` gets a fresh SITL (sitl.harness.HauvSitl: both processes,
lockstep, free loopback ports, its own folder under the test's tmp_path), ended with its
processes when the test ends, pass or fail. Options by marker, on the test, its class or its
module (the nearest wins, name by name):

    @pytest.mark.hauv_sitl(speedup=0, seed=3, params={"CUT_BAND_M": 0.1},
                           world={"water_depth_m": 2.0}, mission="my.plan")

When such a test fails, its report gains a "hauv-sitl" section: the tlog, truth-log and
process-log paths and the last lines of both processes' logs. Tests using the fixture carry
the `hauv_sitl` marker, so `-m "not hauv_sitl"` leaves them out.
"""

from __future__ import annotations

from collections.abc import Iterator

import pytest

MARKER = "hauv_sitl"
OPTIONS = ("speedup", "seed", "params", "world", "mission", "vehicle")
_RUNNING = pytest.StashKey[object]()


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line(
        "markers", f"{MARKER}(speedup=0, seed=0, params=None, world=None, mission=None, "
                   "vehicle=None): "
                   "uses a hauv-sitl SITL (the hauv_sitl fixture); its options")


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    for item in items:
        if MARKER in getattr(item, "fixturenames", ()):
            item.add_marker(MARKER)


def options(node: pytest.Item) -> dict[str, object]:
    """The marker options that apply to a test: module, then class, then the test's own."""
    kw: dict[str, object] = {}
    for mark in reversed(list(node.iter_markers(MARKER))):
        if mark.args:
            raise pytest.UsageError(f"{node.nodeid}: @pytest.mark.{MARKER} takes keywords "
                                    f"only ({', '.join(OPTIONS)})")
        unknown = sorted(set(mark.kwargs) - set(OPTIONS))
        if unknown:
            raise pytest.UsageError(f"{node.nodeid}: @pytest.mark.{MARKER}: unknown "
                                    f"{', '.join(unknown)}; the options are "
                                    f"{', '.join(OPTIONS)}")
        kw.update(mark.kwargs)
    return kw


@pytest.fixture
def hauv_sitl(request: pytest.FixtureRequest, tmp_path) -> Iterator[object]:
    """A running SITL: `.vehicle` (arm, takeoff, goto, upload, start_mission, wait_landed,
    status, ...), `.truth()` (the sim's ground truth), `.logs` (the log paths)."""
    from sitl.harness import HauvSitl
    sitl = HauvSitl(tmp_path / "hauv-sitl", **options(request.node))  # type: ignore[arg-type]
    request.node.stash[_RUNNING] = sitl
    with sitl:
        yield sitl


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item: pytest.Item, call: pytest.CallInfo) -> Iterator[None]:
    outcome = yield
    report = outcome.get_result()
    sitl = item.stash.get(_RUNNING, None)
    if sitl is not None and report.failed and call.when in ("setup", "call"):
        report.sections.append(("hauv-sitl", sitl.report()))  # type: ignore[attr-defined]
