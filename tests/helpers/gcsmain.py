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


def fails(r: subprocess.CompletedProcess, code: int, text: str) -> None:
    """hauv-gcs refused as a user should see it: exit code `code`, one line on stderr that
    starts `hauv-gcs: ` and holds `text`, no traceback."""
    assert r.returncode == code, (r.returncode, r.stdout, r.stderr)
    assert text in r.stderr, r.stderr
    assert r.stderr.startswith("hauv-gcs: ") and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
