"""docs/mavlink.md names every message and command the code answers and sends. The
dispatchers are if-chains, not tables: sitl.mavlinkdoc lists their messages and commands by
hand, and these tests read the names the code compares against (its AST) and check both ways."""

from __future__ import annotations

import ast
import inspect
import re
import textwrap
from pathlib import Path

import pytest

from autopilot.link import commands, extnav, gcs_link, missions, sim_link, telemetry
from sitl import mavlinkdoc

LINK = Path(gcs_link.__file__).parent
HIL = Path(inspect.getfile(telemetry)).parent.parent.parent / "sim" / "hil.py"


def _names(node: ast.AST, prefix: str) -> set[str]:
    """mavlink.PREFIX* attributes under node, without the prefix."""
    return {n.attr.removeprefix(prefix) for n in ast.walk(node)
            if isinstance(n, ast.Attribute) and isinstance(n.value, ast.Name)
            and n.value.id == "mavlink" and n.attr.startswith(prefix)}


def _function(obj: object) -> ast.AST:
    return ast.parse(textwrap.dedent(inspect.getsource(obj)))


def _built(path: Path) -> set[str]:
    """The messages a file builds: mavlink.MAVLink_NAME_message(...)."""
    return {m.upper() for m in re.findall(r"mavlink\.MAVLink_(\w+?)_message\b", path.read_text())}


@pytest.fixture(scope="module")
def page() -> tuple[str, str]:
    """The page's ground-station part and its simulator part."""
    text = mavlinkdoc.mavlink_page()
    gcs, _, sim = text.partition("## Simulator link")
    return gcs, sim


def test_every_message_the_link_dispatches_is_listed() -> None:
    code = _names(_function(gcs_link.GcsLink._dispatch), "MAVLINK_MSG_ID_")
    assert code == set(mavlinkdoc.RECEIVED)


def test_every_command_handled_is_listed() -> None:
    code = (_names(_function(commands.command), "MAV_CMD_")
            | _names(_function(gcs_link.GcsLink._link_command), "MAV_CMD_"))
    assert {f"MAV_CMD_{c}" for c in code} == set(mavlinkdoc.COMMANDS)


def test_every_table_entry_is_on_the_page(page: tuple[str, str]) -> None:
    gcs, _ = page
    ids = (set(telemetry.STREAMS) | set(telemetry.ALIASES) | set(telemetry.ON_REQUEST)
           | set(missions.MESSAGE_IDS) | set(extnav.MESSAGE_IDS))
    for mid in ids:
        assert f"`{mavlinkdoc.msg_name(mid)}`" in gcs, mid
    for name in _names(_function(gcs_link.GcsLink._link_command), "MAVLINK_MSG_ID_"):
        assert f"| `{name}` |" in gcs.partition("### Sent on request")[2], name
    for cmd in mavlinkdoc.COMMANDS:
        assert f"| `{cmd}` |" in gcs


def test_every_message_the_autopilot_builds_is_on_the_page(page: tuple[str, str]) -> None:
    gcs, sim = page
    for f in sorted(LINK.glob("*.py")):
        for name in _built(f):
            assert f"`{name}`" in (sim if f.name == "sim_link.py" else gcs), (f.name, name)


def test_the_sim_link_is_on_the_page(page: tuple[str, str]) -> None:
    _, sim = page
    for name in _built(HIL):
        assert f"| `{name}` |" in sim.partition("### What the autopilot takes")[0], name
    taken = _names(_function(sim_link.SimLink._dispatch), "MAVLINK_MSG_ID_")
    taken.add(mavlinkdoc.msg_name(sim_link.TRUTH_ID))
    assert taken == set(mavlinkdoc.SIM_TAKEN)


def test_a_handler_missing_from_the_list_fails(monkeypatch: pytest.MonkeyPatch) -> None:
    fewer = {k: v for k, v in mavlinkdoc.RECEIVED.items() if k != "MANUAL_CONTROL"}
    monkeypatch.setattr(mavlinkdoc, "RECEIVED", fewer)  # the table's order kept
    with pytest.raises(AssertionError):
        test_every_message_the_link_dispatches_is_listed()
