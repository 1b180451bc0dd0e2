"""The sweep's engine: a Dask client on a local cluster started here or on an existing
scheduler, each run a task (sitl.sweep.campaign.fly); a task lost with its worker is a failed row;
and the terminal's progress bar."""

from __future__ import annotations

import time
from collections.abc import Callable

from sitl.sweep.campaign import RunRow, RunSpec, draw
from sitl.sweep.truthtrack import Figures

NO_FIGURES = Figures(None, None, None, None, 0.0, None)
WORKER_WAIT_S = 60.0  # an existing cluster gets this long to have a worker


def lost_row(spec: RunSpec, why: str) -> RunRow:
    """The row of a run whose worker was lost (it raised outside the flight)."""
    d = draw(spec)
    return RunRow(spec.run, d.seed, False, f"lost: {why}", NO_FIGURES, 0.0, 0.0, d.values)


class Engine:
    """A Dask client: on a LocalCluster of `workers` processes started here, or on the
    scheduler at `address`. close() ends what was started here (only that)."""

    def __init__(self, workers: int, address: str | None = None) -> None:
        import logging

        from distributed import Client, LocalCluster
        self.cluster = None
        if address:
            self.client = Client(address, timeout="15s")
            try:
                self.client.wait_for_workers(1, timeout=WORKER_WAIT_S)
            except TimeoutError:
                self.client.close()
                raise TimeoutError(f"no worker joined within {WORKER_WAIT_S:g} s") from None
            self.label = f"scheduler {address}, {len(self.client.nthreads())} workers"
        else:
            self.cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                        host="127.0.0.1", dashboard_address=None,
                                        silence_logs=logging.CRITICAL)
            self.client = Client(self.cluster)
            self.client.run(_ignore_ctrl_c)  # a terminal's Ctrl-C is ours to handle
            self.label = f"{workers} local worker{'s' if workers > 1 else ''}"

    def warm(self) -> None:
        """Import the run's code on every worker (before a timed campaign)."""
        self.client.run(_warm)

    def run(self, specs: list[RunSpec], on_row: Callable[[RunRow], None]) -> list[RunRow]:
        """Every run; on_row(row) as each finishes. KeyboardInterrupt cancels what is left
        (the rows finished so far have been given to on_row)."""
        from distributed import as_completed

        from sitl.sweep.campaign import fly
        futures = self.client.map(fly, specs, key=[f"hauv-run-{s.campaign_seed}-{s.run}-"
                                                   f"{time.monotonic_ns()}" for s in specs])
        by_key = {f.key: s for f, s in zip(futures, specs)}
        rows: list[RunRow] = []
        try:
            for fut in as_completed(futures):
                try:
                    row = fut.result()
                except Exception as exc:  # noqa: BLE001 - a lost worker is a failed row
                    row = lost_row(by_key[fut.key], f"{type(exc).__name__}: {exc}")
                rows.append(row)
                on_row(row)
        except KeyboardInterrupt:
            self.client.cancel(futures)
            raise
        return rows

    def close(self) -> None:
        import contextlib
        with contextlib.suppress(Exception):
            self.client.close(timeout=10)
        if self.cluster is not None:
            with contextlib.suppress(Exception):
                self.cluster.close(timeout=20)


def _ignore_ctrl_c() -> None:
    """In a local worker: SIGINT ignored, so that a terminal's Ctrl-C (sent to the whole
    process group) reaches only the sweep, which then ends the workers in order."""
    import signal
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _warm() -> bool:
    import sitl.sweep.campaign  # noqa: F401
    from autopilot.link import gcs_link  # noqa: F401
    from sim import simulator  # noqa: F401
    return True


class Progress:
    """Runs done, failed so far and the ETA: a live bar on a terminal (rich, on stderr),
    else a line on stderr at every tenth of the runs."""

    def __init__(self, total: int, label: str) -> None:
        import sys
        self.total, self.label, self.done, self.failed = total, label, 0, 0
        self.t0 = time.monotonic()
        self.bar = None
        if sys.stderr.isatty():
            from rich.console import Console
            from rich.progress import (
                BarColumn,
                MofNCompleteColumn,
                TextColumn,
                TimeElapsedColumn,
                TimeRemainingColumn,
            )
            from rich.progress import Progress as Bar
            self.bar = Bar(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                           TextColumn("runs, [red]{task.fields[failed]} failed"),
                           TimeElapsedColumn(), TextColumn("ETA"), TimeRemainingColumn(),
                           console=Console(stderr=True))
            self.task = self.bar.add_task(label, total=total, failed=0)

    def __enter__(self) -> Progress:
        if self.bar is not None:
            self.bar.start()
        return self

    def __exit__(self, *_: object) -> None:
        if self.bar is not None:
            self.bar.stop()

    def __call__(self, row: RunRow) -> None:
        import sys
        self.done += 1
        self.failed += not row.completed
        if self.bar is not None:
            self.bar.update(self.task, advance=1, failed=self.failed)
            return
        step = max(1, self.total // 10)
        if self.done % step == 0 or self.done == self.total:
            spent = time.monotonic() - self.t0
            eta = spent / self.done * (self.total - self.done)
            print(f"{self.label}: {self.done}/{self.total} runs, {self.failed} failed, "
                  f"{spent:.0f} s, ETA {eta:.0f} s", file=sys.stderr, flush=True)
