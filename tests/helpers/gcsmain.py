"""hauv-gcs's main() run in the test's process: the code the console script calls, without a
Python start for each command (each costs more CPU than most commands themselves)."""

from __future__ import annotations

import contextlib
import io
import subprocess

from gcs import cli as gcs_cli


def gcs_main(*argv: str) -> subprocess.CompletedProcess:
    """Its exit code, stdout and stderr, as a finished process's. Every wait in it is bounded
    by its own --timeout or --wait."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = gcs_cli.main(list(argv))
        except SystemExit as exc:  # argparse's refusals
            code = exc.code if isinstance(exc.code, int) else 2
    return subprocess.CompletedProcess(["hauv-gcs", *argv], code, out.getvalue(),
                                       err.getvalue())
