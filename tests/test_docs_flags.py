"""Every flag of hauv-sitl, hauv-gcs, hauv-sim and hauv-autopilot shown in a shell block of
README.md or docs/*.md exists in that command's (or subcommand's) --help: the parsers are
built in process from each command's main, which stops at its parse (nothing runs)."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.helpers.mdcheck import Commands, flag_problems

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def cmds() -> Commands:
    return Commands()


def test_every_flag_in_the_docs_exists(cmds: Commands) -> None:
    problems = flag_problems(ROOT, cmds)
    assert not problems, "\n".join(problems)


def test_subcommands_are_their_own_parsers(cmds: Commands) -> None:
    assert "--vary" in cmds.parser("hauv-sitl", "sweep")._option_string_actions
    assert "--vary" not in cmds.parser("hauv-sitl", "")._option_string_actions
    assert "--check" in cmds.parser("hauv-sitl", "params")._option_string_actions
    assert "--title" in cmds.parser("hauv-sim", "plot")._option_string_actions
    assert {"bench", "sweep", "vehicle", "params"} <= set(cmds.words["hauv-sitl"])


def test_a_made_up_flag_is_named(tmp_path: Path, cmds: Commands) -> None:
    root = tmp_path / "tree"
    (root / "docs").mkdir(parents=True)  # no README: only this page's flags
    (root / "docs" / "x.md").write_text(
        "```sh\n"
        "hauv-sitl sweep missions/naviator.yaml --runs 4 --vary mass_kg=1.8:2.2 --worker 2\n"
        "hauv-sitl --demo --vary CUT_BAND_M=0.04:0.1   # a sweep's flag on the SITL\n"
        "hauv-gcs --instance 1 param set RATE_KP 10 --force\n"
        "hauv-gcs disarm --force && hauv-sim plot truth.csv -o x.png --titel T\n"
        "```\n\n"
        "```\n$ hauv-autopilot \\\n    --sim udpin:127.0.0.1:4560 --speed-up 0\n```\n\n"
        "```text\nhauv-sitl --not-checked-in-a-text-block\n```\n\n"
        "Set it with `hauv-sitl --parms FILE`, a typo.\n")
    problems = flag_problems(root, cmds)
    named = sorted(p.split(": ", 1)[1] for p in problems)
    assert named == [
        "hauv-autopilot: --speed-up is not a flag of `hauv-autopilot --help`",
        "hauv-gcs param: --force is not a flag of `hauv-gcs param --help`",
        "hauv-sim plot: --titel is not a flag of `hauv-sim plot --help`",
        "hauv-sitl sweep: --worker is not a flag of `hauv-sitl sweep --help`",
        "hauv-sitl: --parms is not a flag of `hauv-sitl --help`",
        "hauv-sitl: --vary is not a flag of `hauv-sitl --help`",
    ], problems
    assert any(p.startswith("docs/x.md:9: hauv-autopilot") for p in problems), problems
