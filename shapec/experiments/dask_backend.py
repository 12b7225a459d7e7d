"""The Dask backend: send runs to an existing ``distributed`` scheduler (``--cluster ADDRESS``).

``distributed`` is an optional extra (``pip install 'shapec[cluster]'``), imported only here.
Each run is one task keyed by its run key; workers run ``execute_run`` exactly as local worker
processes do, so the rows are the same (wall-clock columns aside). Recordings are written by
the workers: on a real cluster the sweep folder must be on a file system they share.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence

from shapec.errors import ShapecError
from shapec.experiments.spec import RunSpec
from shapec.experiments.worker import Row, crashed_row, execute_run


def _client(address: str) -> object:
    try:
        from distributed import Client
    except ImportError:
        raise ShapecError(
            "error: --cluster needs the optional dask extra: pip install 'shapec[cluster]'"
        ) from None
    try:
        return Client(address, timeout="10s")
    except (OSError, TimeoutError, ValueError) as err:
        raise ShapecError(
            f"error: --cluster: cannot reach a scheduler at {address}: {err}"
        ) from err


def dask_rows(
    runs: Sequence[RunSpec], address: str, record_path: Callable[[RunSpec], str | None]
) -> Iterator[Row]:
    """Rows of ``runs`` computed on the cluster at ``address``, as they finish."""
    if not runs:
        return
    from distributed import as_completed

    client = _client(address)
    futures: dict[object, RunSpec] = {}
    try:
        futures = {
            client.submit(  # type: ignore[attr-defined]
                execute_run, run, record_path(run), key=f"shapec-run-{run.key}", pure=False
            ): run
            for run in runs
        }
        for fut, result in as_completed(futures, with_results=True, raise_errors=False):
            run = futures[fut]
            if isinstance(result, BaseException):
                # The scheduler gave up on it (e.g. KilledWorker: it took workers down with it).
                yield crashed_row(run, f"cluster: {type(result).__name__}: {result}")
            else:
                yield result
            fut.release()
    finally:
        client.cancel(list(futures))  # type: ignore[attr-defined]  # no-op once all are done
        client.close()  # type: ignore[attr-defined]
