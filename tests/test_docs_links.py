"""Every relative link in README.md and docs/*.md resolves: the file exists and, for a
Markdown file, the #anchor is one GitHub makes of one of its headings."""

from __future__ import annotations

import shutil
from pathlib import Path

from tests.helpers.mdcheck import github_slug, link_problems

ROOT = Path(__file__).resolve().parent.parent


def test_every_link_resolves() -> None:
    problems = link_problems(ROOT)
    assert not problems, "\n".join(problems)


def test_anchors_as_github_makes_them() -> None:
    assert github_slug("params/vehicle.yaml") == "paramsvehicleyaml"
    assert github_slug("Vehicles as data: `--vehicle`") == "vehicles-as-data---vehicle"
    assert github_slug("autopilot: interface_cut") == "autopilot-interface_cut"
    assert github_slug("[The docs](docs/x.md) (generated)") == "the-docs-generated"


def _copy(tmp: Path) -> Path:
    root = tmp / "tree"
    root.mkdir()
    shutil.copy(ROOT / "README.md", root)
    shutil.copytree(ROOT / "docs", root / "docs")
    for p in ROOT.iterdir():  # the rest of the tree, as it is
        if p.name not in ("README.md", "docs"):
            (root / p.name).symlink_to(p)
    return root


def test_a_broken_link_and_anchor_are_named(tmp_path: Path) -> None:
    root = _copy(tmp_path)
    before = set(link_problems(root))  # the tree's own (none, if test_every_link_resolves)
    page = root / "docs" / "vehicle-file.md"
    text = page.read_text()
    text = text.replace("](parameters.md#paramsvehicleyaml)", "](parameters.md#no-such-group)", 1)
    text = text.replace("](../vehicles/hydrone.yaml)", "](../vehicles/hydrofoil.yaml)")
    page.write_text(text + "\nSee [the sweep](../CAMPAIGN.md).\n")
    problems = sorted(set(link_problems(root)) - before)
    assert any("parameters.md#no-such-group: no heading" in p for p in problems), problems
    assert any("hydrofoil.yaml: no such file" in p for p in problems), problems
    assert any("../CAMPAIGN.md: no such file" in p for p in problems), problems
    assert len(problems) == 3
