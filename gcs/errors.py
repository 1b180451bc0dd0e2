"""The ground station's one error: what the CLI prints, and its exit status."""

from __future__ import annotations


class GcsError(RuntimeError):
    """A one-line reason the CLI prints; `code` is its exit status (1 refused, 3 timed out)."""

    def __init__(self, text: str, code: int = 1) -> None:
        super().__init__(text)
        self.code = code
