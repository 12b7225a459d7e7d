"""Drive a sweep: skip runs already in the table, run the rest, append each row as it lands.

Backends (each yields rows as runs finish, in any order):
- ``inline``: this process, one run after another (``--workers 0``; handy under a debugger);
- ``local``: a ``ProcessPoolExecutor`` with the spawn start method (the default, all cores);
  a worker process that dies takes the runs in flight with it, so those are run again one by
  one in a fresh process, and the one that kills its process again is a ``crashed`` row;
- ``dask``: an existing ``distributed`` scheduler (``--cluster ADDRESS``); the scheduler
  reschedules runs of lost workers itself, a run it gives up on is a ``crashed`` row.
The parent process is the table's only writer, so rows never interleave.
"""

from __future__ import annotations

import fcntl
import multiprocessing
import os
import signal
import sys
import time
from collections import deque
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from contextlib import closing, contextmanager, nullcontext
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from shapec.errors import ShapecError
from shapec.experiments.algorithms import lookup
from shapec.experiments.checks import check_runs
from shapec.experiments.spec import RunSpec, SweepSpec, canonical_json, expand
from shapec.experiments.table import LOST, ResultsTable, table_columns
from shapec.experiments.worker import Row, crashed_row, execute_run
from shapec.runs import atomic_write_text, make_folder
from shapec.sim import compiled

RESULTS_NAME = "results.csv"
SPEC_NAME = "sweep.json"


class SweepInterrupted(ShapecError):
    """Ctrl-C (or SIGTERM) during a sweep: the rows written so far are kept."""

    exit_code = 130


@dataclass
class SweepSummary:
    """What a sweep did."""

    table: Path
    total: int
    skipped: int
    counts: dict[str, int] = field(default_factory=dict)  # status -> rows written now
    lost: int = 0  # of the crashed rows written now, those the infrastructure lost

    @property
    def written(self) -> int:
        return sum(self.counts.values())


ProgressHook = Callable[[Row], None]


def run_sweep(
    spec: SweepSpec,
    out_dir: Path,
    *,
    workers: int | None = None,
    cluster: str | None = None,
    record: bool = False,
    retry_failed: bool = False,
    on_start: Callable[[int, int], None] | None = None,
    on_row: ProgressHook | None = None,
) -> SweepSummary:
    """Run every run of ``spec`` not yet in ``out_dir/results.csv``; returns the counts.

    Every run's options are checked first; then the folder's lock is taken, and only while
    it is held are ``sweep.json`` (atomically) and the table written.
    """
    runs = expand(spec)
    check_runs(runs, record)
    if cluster is not None:  # a bad address is refused before the folder is touched
        from shapec.experiments.dask_backend import check_cluster

        check_cluster(cluster)
    make_folder(out_dir, f"cannot make the sweep folder {out_dir}")
    with folder_lock(out_dir):
        text = canonical_json(spec.to_json()) + "\n"
        _check_same_experiment(out_dir, text)
        atomic_write_text(out_dir / SPEC_NAME, text, force=True)
        return _run_locked(spec, runs, out_dir, workers, cluster, record, retry_failed,
                           on_start, on_row)  # fmt: skip


def _check_same_experiment(out_dir: Path, text: str) -> None:
    """Refuse a folder that holds another experiment: one table must not mix two specs."""
    import json

    path = out_dir / SPEC_NAME
    try:
        old = path.read_text(encoding="utf-8")
    except FileNotFoundError:  # a new folder (a results.csv alone is checked as a table)
        return
    except (OSError, UnicodeDecodeError) as err:
        raise ShapecError(f"error: cannot read {path}: {err}") from None
    if old == text:
        return
    try:
        before, now = json.loads(old), json.loads(text)
        differ = sorted(k for k in {*before, *now} if before.get(k) != now.get(k))
    except (json.JSONDecodeError, AttributeError):
        differ = []
    what = f" (they differ in {', '.join(differ)})" if differ else ""
    raise ShapecError(f"error: {out_dir} holds another sweep{what}; a folder holds one "
                      "experiment: use another --out folder")  # fmt: skip


@contextmanager
def folder_lock(out_dir: Path) -> Iterator[None]:
    """Hold the sweep folder's exclusive lock (``flock`` on the folder itself) or refuse."""
    fd = os.open(out_dir, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise ShapecError(
                f"error: {out_dir} is being written by another sweep; nothing was changed"
            ) from None
        yield
    finally:
        os.close(fd)  # closing the only descriptor releases the lock


def _run_locked(
    spec: SweepSpec,
    runs: list[RunSpec],
    out_dir: Path,
    workers: int | None,
    cluster: str | None,
    record: bool,
    retry_failed: bool,
    on_start: Callable[[int, int], None] | None,
    on_row: ProgressHook | None,
) -> SweepSummary:
    columns = table_columns(_stat_columns(spec))
    with ResultsTable.open(out_dir / RESULTS_NAME, columns) as table:
        done = table.done_keys(retry_failed=retry_failed)
        todo = [r for r in runs if r.key not in done]
        lost = len(table.lost_keys() & {r.key for r in todo})
        if lost:
            print(f"note: {lost} runs the infrastructure lost last time (a scheduler or worker "
                  "lost, error 'lost: ...') are run again", file=sys.stderr)  # fmt: skip
        summary = SweepSummary(table=table.path, total=len(runs), skipped=len(runs) - len(todo))
        if on_start is not None:
            on_start(len(todo), summary.skipped)
        record_dir = (out_dir / "recordings").resolve() if record else None
        if record_dir is not None:
            make_folder(record_dir, f"cannot make the recordings folder {record_dir}")
        rows = _backend(todo, workers=workers, cluster=cluster, record_dir=record_dir)
        with closing(rows), _terminate_as_interrupt():
            try:
                for row in rows:
                    row["recording"] = _relative(row.get("recording"), out_dir)
                    table.append(row)
                    summary.counts[row["status"]] = summary.counts.get(row["status"], 0) + 1
                    summary.lost += str(row.get("error") or "").startswith(LOST)
                    if on_row is not None:
                        on_row(row)
            except KeyboardInterrupt:
                raise SweepInterrupted(
                    f"interrupted: {summary.written} new rows are in {table.path}; "
                    "run the same command again to finish the sweep"
                ) from None
    return summary


def _stat_columns(spec: SweepSpec) -> list[str]:
    cols: list[str] = []
    for a in spec.algorithms:
        algo = lookup(a.name)
        if algo is not None and algo.runner == a.runner:
            cols += algo.stats
    return cols


def _relative(recording: Any, out_dir: Path) -> str | None:
    if not recording:
        return None
    path = Path(recording)
    try:
        return str(path.resolve().relative_to(out_dir.resolve()))
    except ValueError:
        return str(path)


def _record_path(run: RunSpec, record_dir: Path | None) -> str | None:
    return str(record_dir / f"{run.key}.rrd") if record_dir is not None else None


def _backend(
    runs: Sequence[RunSpec], *, workers: int | None, cluster: str | None, record_dir: Path | None
) -> Iterator[Row]:
    if cluster is not None:
        from shapec.experiments.dask_backend import dask_rows

        return dask_rows(runs, cluster, lambda r: _record_path(r, record_dir))
    if workers == 0:
        if len(runs) > 1:  # many runs in this process: the compiled kernels pay once loaded
            compiled.many_runs()
        return (execute_run(r, _record_path(r, record_dir)) for r in runs)
    n = workers if workers is not None else (os.cpu_count() or 1)
    return local_rows(runs, n, lambda r: _record_path(r, record_dir))


def _worker_init(parent: int) -> None:
    """Set up a worker: ignore Ctrl-C, die with the parent (see ``die_with_parent``), and
    load the simulator's compiled kernels at the first run that can use them (a worker runs
    many runs: ``shapec.sim.compiled.many_runs``; the runs' results do not change)."""
    # Ctrl-C reaches the whole process group; only the parent handles it (and stops workers).
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    die_with_parent(parent)
    compiled.many_runs()


def die_with_parent(parent: int) -> None:
    """End this process when ``parent`` dies, even by SIGKILL (no cleanup runs there).

    Linux: ``prctl(PR_SET_PDEATHSIG, SIGKILL)``; elsewhere, or as well, a daemon thread that
    polls ``os.getppid()``. Without it a killed sweep leaves its workers (and with them
    multiprocessing's resource tracker) running.
    """
    import threading

    if sys.platform.startswith("linux"):
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGKILL, 0, 0, 0)  # 1 = PR_SET_PDEATHSIG
    if os.getppid() != parent:  # the parent died before the line above
        os._exit(1)

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(1.0)
        os._exit(1)

    threading.Thread(target=watch, name="die-with-parent", daemon=True).start()


def local_rows(
    runs: Sequence[RunSpec], workers: int, record_path: Callable[[RunSpec], str | None]
) -> Iterator[Row]:
    """Rows of ``runs`` computed on ``workers`` spawned processes, as they finish."""
    pending = deque(runs)
    while pending:
        suspects: list[RunSpec] = []
        yield from _pool_session(pending, workers, record_path, suspects)
        # The pool broke: retry each run that was in flight alone, to find the one to blame.
        for run in suspects:
            lost: list[RunSpec] = []
            rows = list(_pool_session(deque([run]), 1, record_path, lost))
            yield from rows if rows else [crashed_row(run, "worker process died during the run")]


def _pool_session(
    pending: deque[RunSpec],
    workers: int,
    record_path: Callable[[RunSpec], str | None],
    suspects: list[RunSpec],
) -> Iterator[Row]:
    """Run from ``pending`` until it is empty or the pool breaks (then fill ``suspects``)."""
    ctx = multiprocessing.get_context("spawn")
    pool = ProcessPoolExecutor(
        workers, mp_context=ctx, initializer=_worker_init, initargs=(os.getpid(),)
    )
    inflight: dict[Future[Row], RunSpec] = {}
    try:
        while pending or inflight:
            # A short queue per worker: when a worker dies, few runs are in doubt.
            while pending and len(inflight) < 2 * workers:
                run = pending.popleft()
                try:
                    inflight[pool.submit(execute_run, run, record_path(run))] = run
                except BrokenProcessPool:
                    pending.appendleft(run)
                    suspects.extend(inflight.values())
                    return
            done, _ = wait(inflight, return_when=FIRST_COMPLETED)
            broken = False
            for fut in done:
                run = inflight.pop(fut)
                try:
                    yield fut.result()
                except BrokenProcessPool:
                    suspects.append(run)
                    broken = True
            if broken:
                suspects.extend(inflight.values())
                inflight.clear()
                return
    finally:
        _stop_pool(pool)


def _stop_pool(pool: ProcessPoolExecutor) -> None:
    """Shut the pool down without waiting for runs still going (interrupt or break)."""
    procs = list(getattr(pool, "_processes", {}).values())  # no public handle on the workers
    pool.shutdown(wait=False, cancel_futures=True)
    for proc in procs:
        if proc.is_alive():
            proc.terminate()
    for proc in procs:
        proc.join(timeout=5)


def _terminate_as_interrupt() -> Any:
    """Treat SIGTERM like Ctrl-C in the main thread, so a killed sweep stops cleanly."""
    import threading

    if threading.current_thread() is not threading.main_thread():
        return nullcontext()
    return _SigtermGuard()


class _SigtermGuard:
    def __enter__(self) -> None:
        self._previous = signal.signal(signal.SIGTERM, self._raise)

    @staticmethod
    def _raise(signum: int, frame: object) -> None:
        raise KeyboardInterrupt

    def __exit__(self, *exc: object) -> None:
        signal.signal(signal.SIGTERM, self._previous)
