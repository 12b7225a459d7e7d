"""Work that runs on the second core while the main thread is inside chipmunk's native step.

cffi releases the GIL for the duration of every call into chipmunk, so a compiled kernel that
releases it too (numba ``nogil``) can run in another thread meanwhile. ``Overlap`` is one such
worker thread: the world hands it a job that touches only data the space never touches in that
step (the lone robots' rows: by construction nothing in the space reaches them), and joins it
before anything reads that data. Each job writes rows no other code writes until the join, so
the result does not depend on how the two threads interleave: the run is the same bit for bit
with the overlap or without it.
"""

from __future__ import annotations

import queue
import threading
from collections.abc import Callable
from typing import Any

_Job = tuple[Callable[..., Any], tuple[Any, ...]]


class Overlap:
    """One daemon worker thread that runs one job at a time (started at the first job)."""

    def __init__(self) -> None:
        self._jobs: queue.SimpleQueue[_Job | None] = queue.SimpleQueue()
        self._done: queue.SimpleQueue[BaseException | None] = queue.SimpleQueue()
        self._thread: threading.Thread | None = None
        self._pending = False

    def start(self, fn: Callable[..., Any], *args: Any) -> None:
        """Run ``fn(*args)`` in the worker; ``join`` before reading what it writes."""
        if self._pending:
            raise RuntimeError("the worker's last job was never joined")
        if self._thread is None:
            self._thread = threading.Thread(target=self._serve, name="shapec-overlap", daemon=True)
            self._thread.start()
        self._pending = True
        self._jobs.put((fn, args))

    def join(self) -> None:
        """Wait for the job started last; its exception, if it raised one, is raised here."""
        if not self._pending:
            return
        self._pending = False
        error = self._done.get()
        if error is not None:
            raise error

    def close(self) -> None:
        """Stop the worker thread (a later ``start`` starts a new one)."""
        self.join()
        if self._thread is not None:
            self._jobs.put(None)
            self._thread.join()
            self._thread = None

    def _serve(self) -> None:
        while (job := self._jobs.get()) is not None:
            fn, args = job
            try:
                fn(*args)
            except BaseException as error:  # handed to the joining thread
                self._done.put(error)
            else:
                self._done.put(None)


_local = threading.local()


def worker() -> Overlap:
    """The worker of the calling thread: one for all the worlds a thread steps (a sweep
    makes a world a run), so that worker threads do not pile up."""
    found = getattr(_local, "overlap", None)
    if found is None:
        found = _local.overlap = Overlap()
    return found
