"""The generated reference pages (docs/parameters.md, docs/vehicle-file.md, docs/mavlink.md)
are what `hauv-sitl params --markdown` writes from the declarations today, and the vehicle
file examples in docs/vehicle-file.md load."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import pytest

import params
import vehicles
from sitl import paramsdoc

DOCS = Path(__file__).resolve().parent.parent / "docs"


@pytest.fixture(scope="module")
def made() -> dict[str, str]:
    return paramsdoc.pages()


def test_the_pages_are_current(made: dict[str, str]) -> None:
    stale = paramsdoc.stale(DOCS, made)
    assert not stale, (f"stale, not what the declarations make: docs/{', docs/'.join(stale)}; "
                       "run `hauv-sitl params --markdown` and commit docs/")


def test_check_names_a_stale_page(tmp_path: Path, made: dict[str, str],
                                  capsys: pytest.CaptureFixture[str]) -> None:
    assert paramsdoc.main(["--markdown", "--out", str(tmp_path)]) == 0
    assert paramsdoc.main(["--markdown", "--check", "--out", str(tmp_path)]) == 0
    page = tmp_path / "parameters.md"
    page.write_text(page.read_text() + "| `RATE_KP` | 11.0 | edited by hand |\n")
    (tmp_path / "mavlink.md").unlink()
    capsys.readouterr()
    assert paramsdoc.main(["--markdown", "--check", "--out", str(tmp_path)]) == 1
    err = capsys.readouterr().err
    assert "parameters.md is stale" in err and "mavlink.md is stale" in err
    assert "vehicle-file.md" not in err


def test_every_declaration_is_on_the_page(made: dict[str, str]) -> None:
    page = made["parameters.md"]
    for stem in paramsdoc.FILES:
        for d in params.load(stem).values():
            row = (f"| `{d.name}` | {paramsdoc.number(d.value)} | {paramsdoc.cell(d.unit)} | "
                   f"{paramsdoc.number(d.min, d.is_int)}..{paramsdoc.number(d.max, d.is_int)}"
                   f" | {paramsdoc.cell(d.source)} | {paramsdoc.cell(d.doc)} |")
            assert row in page, d.name
        for a in params.load_aliases(stem):
            assert f"| `{a}` |" in page


def test_a_pipe_in_a_doc_is_escaped() -> None:
    assert paramsdoc.cell("|f|/g\nleaves") == "\\|f\\|/g leaves"


def test_the_vehicle_file_examples_load(tmp_path: Path, made: dict[str, str]) -> None:
    examples = re.findall(r"```yaml\n(.*?)```", made["vehicle-file.md"], re.S)
    assert len(examples) >= 2
    for k, text in enumerate(examples):
        f = tmp_path / f"example{k}.yaml"
        f.write_text(text)
        v = vehicles.load(f)
        assert v.n_rotors >= 4
    assert vehicles.load(tmp_path / "example1.yaml").values["mass_kg"] == 2.2


def test_the_pages_are_deterministic(tmp_path: Path, made: dict[str, str]) -> None:
    shutil.copytree(DOCS, tmp_path / "docs")
    assert paramsdoc.pages() == made


def test_hauv_sitl_dispatches_params(capsys: pytest.CaptureFixture[str]) -> None:
    from sitl.cli import main
    assert main(["params", "--markdown", "--check"]) == 0  # the tree's pages: current
    assert main(["params"]) == 0
    assert "autopilot RATE_KP" in capsys.readouterr().out
