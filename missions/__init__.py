"""Missions shipped with hauv-sitl (YAML, see hauv.missionfile); `path(name)` finds one."""

from pathlib import Path

DIR = Path(__file__).parent


def path(name: str) -> Path:
    """The shipped mission file `name` (with or without .yaml)."""
    return DIR / (name if name.endswith(".yaml") else f"{name}.yaml")
