"""The code base stays ruff-clean (the rules are in pyproject.toml)."""

import ast
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_ruff_clean():
    if shutil.which("ruff") is None and subprocess.run(
            [sys.executable, "-m", "ruff", "--version"], capture_output=True).returncode != 0:
        pytest.fail("ruff is part of the test extra: pip install -e '.[test]'")
    res = subprocess.run([sys.executable, "-m", "ruff", "check", str(ROOT)],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stdout + res.stderr


PACKAGES = ("params", "hauv", "missions", "sim", "autopilot", "gcs", "sitl")


def test_import_rules_hold():
    """The contracts in pyproject.toml: the layers, pymavlink only in the MAVLink shells, no
    import cycle in any package (type-only imports included)."""
    exe = Path(sys.executable).with_name("lint-imports")
    assert exe.exists(), "import-linter is part of the test extra: pip install -e '.[test]'"
    res = subprocess.run([str(exe), str(ROOT / "pyproject.toml")], cwd=ROOT,
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stdout + res.stderr


def _private_definitions(tree: ast.AST) -> set[str]:
    """Names starting with one underscore that a module defines: functions, classes, module
    names and attributes it assigns (self._x = ...)."""
    out: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
            out.add(node.name)
        elif isinstance(node, ast.Name) and isinstance(node.ctx, ast.Store):
            out.add(node.id)
        elif (isinstance(node, ast.Attribute) and isinstance(node.ctx, ast.Store)
              and isinstance(node.value, ast.Name) and node.value.id in ("self", "cls")):
            out.add(node.attr)
    return {n for n in out if n.startswith("_") and not n.startswith("__")}


def test_no_private_name_is_used_across_modules():
    """A name with a leading underscore stays inside the module that defines it: no
    `from x import _y`, and no `obj._y` where _y is another project module's private name."""
    trees = {p: ast.parse(p.read_text(), str(p)) for pkg in PACKAGES
             for p in sorted((ROOT / pkg).rglob("*.py"))}
    defined = {p: _private_definitions(t) for p, t in trees.items()}
    anywhere = set().union(*defined.values())
    found = []
    for path, tree in trees.items():
        where = path.relative_to(ROOT)
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and (node.module or "").split(".")[0] in PACKAGES:
                found += [f"{where}:{node.lineno}: imports {a.name} from {node.module}"
                          for a in node.names if a.name.startswith("_")]
            elif (isinstance(node, ast.Attribute) and node.attr in anywhere
                  and node.attr not in defined[path]
                  and not (isinstance(node.value, ast.Name) and node.value.id in ("self", "cls"))):
                found.append(f"{where}:{node.lineno}: uses {node.attr}, private elsewhere")
    assert not found, "\n".join(found)
