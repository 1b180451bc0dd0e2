"""The README as a new user reads it: a front page of at most 250 lines, the quick start first,
the speed said once, a link to every page of docs/; and every flag of hauv-sitl, hauv-sim and
hauv-gcs at the head of its page in docs/ (a flag added to a command and not to its page fails
here)."""

from __future__ import annotations

import argparse
import importlib
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
DOCS = ROOT / "docs"


def sections() -> dict[str, str]:
    """{'## heading': the text up to the next ## heading} of README.md."""
    out: dict[str, str] = {}
    head = ""
    for line in README.read_text().splitlines():
        if line.startswith("## "):
            head = line
            out[head] = ""
        elif head:
            out[head] += line + "\n"
    return out


def section(prefix: str) -> str:
    found = [text for head, text in sections().items() if head.startswith(prefix)]
    assert len(found) == 1, f"one README section starting {prefix!r}, found {len(found)}"
    return found[0]


def page_head(name: str) -> str:
    """docs/NAME's text up to its first ## heading: the command's synopsis and flag table."""
    return (DOCS / name).read_text().split("\n## ", 1)[0]


def flags(ap: argparse.ArgumentParser) -> set[str]:
    """The long options of a parser (not its subcommands'), --help aside."""
    return {o for a in ap._actions for o in a.option_strings
            if o.startswith("--") and o != "--help"}


def test_the_quick_start_comes_first_and_speed_is_said_once():
    text = README.read_text()
    heads = [line for line in text.splitlines() if line.startswith("## ")]
    assert heads[0] == "## Quick start", heads[:3]
    assert text.index("## Quick start") < 1200  # right under the first paragraph and picture
    quick = section("## Quick start")
    assert "pytest" in quick and "hauv-sitl --demo" in quick
    # real-time factors and demo durations stand in one paragraph, the one that says where
    # they were measured
    said = [m.group(0) for m in re.finditer(r"\b\d+(\.\d+)?(-\d+)?x real time", text)]
    assert len(said) == 1 and said[0] in quick, said


@pytest.mark.parametrize(("name", "module"), [("simulator.md", "sim.cli"),
                                              ("sitl.md", "sitl.cli"),
                                              ("gcs.md", "gcs.cli")])
def test_every_flag_of_a_command_is_in_its_page(name, module):
    page = page_head(name)
    synopsis = page.split("```")[1] if "```" in page else ""  # the section's first block
    rows = [line for line in page.splitlines() if line.startswith("| `--")]  # its flag table
    shown = set(re.findall(r"--[a-z][a-z0-9-]*", synopsis + "".join(r.split("|")[1] for r in rows)))
    missing = sorted(flags(importlib.import_module(module).parser()) - shown)
    assert not missing, f"docs/{name} does not show {missing}"


def test_the_sentences_a_new_user_tripped_on():
    pages = [README, *sorted(DOCS.glob("*.md"))]
    text = " ".join(" ".join(p.read_text().split()) for p in pages)
    assert "The `development` dialect (common plus the standard modes)." not in text
    # the pytest plugin without this project's test extras
    assert "pip install pytest" in (DOCS / "testing.md").read_text()


def test_the_readme_is_a_front_page():
    lines = README.read_text().splitlines()
    assert len(lines) <= 250, f"README.md has {len(lines)} lines: the reference goes in docs/"


def test_every_page_of_docs_is_linked_from_the_readme():
    linked = set(re.findall(r"\]\(docs/([\w.-]+\.md)(?:#[^)]*)?\)", README.read_text()))
    pages = {p.name for p in DOCS.glob("*.md")}
    assert pages, "no pages in docs/"
    assert not pages - linked, f"README.md links no page {sorted(pages - linked)}"
