"""`--state-dir DIR`: what the autopilot keeps across restarts, written atomically (a temporary
file, fsync, rename, fsync of the directory), so that a kill at any moment leaves either the old
file or the new one. Today: the parameters a ground station set (DIR/params.yaml, only the
values that differ from the declarations).
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import Any

import yaml

import params


class StateDir:
    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.path.mkdir(parents=True, exist_ok=True)

    @property
    def params_file(self) -> Path:
        return self.path / "params.yaml"

    def load_params(self) -> dict[str, Any]:
        """The saved parameter values ({} if none); ParamError if the file is damaged."""
        if not self.params_file.exists():
            return {}
        return params.load_file(self.params_file)

    def save_params(self, values: dict[str, Any]) -> None:
        text = ("# parameters set from a ground station; hauv-autopilot --state-dir reads it\n"
                + yaml.safe_dump(dict(sorted(values.items())), default_flow_style=False))
        write_atomic(self.params_file, text)


def write_atomic(path: Path, text: str) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    dfd = os.open(path.parent, os.O_RDONLY)
    try:
        os.fsync(dfd)
    finally:
        os.close(dfd)
