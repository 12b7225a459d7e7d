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


class Job:
    """One job handed to the worker: ``join`` waits for it and gives its result."""

    __slots__ = ("_args", "_done", "_error", "_fn", "_result")

    def __init__(self, fn: Callable[..., Any], args: tuple[Any, ...]) -> None:
        self._fn, self._args = fn, args
        # Held until the job is done: a bare lock is the cheapest wait there is (an Event
        # is a Condition written in Python).
        self._done = threading.Lock()
        self._done.acquire()
        self._result: Any = None
        self._error: BaseException | None = None

    def run(self) -> None:
        try:
            self._result = self._fn(*self._args)
        except BaseException as error:  # handed to the joining thread
            self._error = error
        finally:
            self._done.release()

    def join(self) -> Any:
        """Wait for the job; its result, or its exception raised here."""
        with self._done:  # free once the job is done
            pass
        if self._error is not None:
            raise self._error
        return self._result


class Overlap:
    """One daemon worker thread that runs the jobs handed to it one after another, in the
    order they came (started at the first job)."""

    def __init__(self) -> None:
        self._jobs: queue.SimpleQueue[Job | None] = queue.SimpleQueue()
        self._thread: threading.Thread | None = None

    def start(self, fn: Callable[..., Any], *args: Any) -> Job:
        """Run ``fn(*args)`` in the worker; ``join`` the job before reading what it writes."""
        if self._thread is None:
            self._thread = threading.Thread(target=self._serve, name="shapec-overlap", daemon=True)
            self._thread.start()
        job = Job(fn, args)
        self._jobs.put(job)
        return job

    def close(self) -> None:
        """Finish the jobs handed in and stop the worker thread (a later ``start`` starts a
        new one)."""
        if self._thread is not None:
            self._jobs.put(None)
            self._thread.join()
            self._thread = None

    def _serve(self) -> None:
        while (job := self._jobs.get()) is not None:
            job.run()


_local = threading.local()


def worker() -> Overlap:
    """The worker of the calling thread: one for all the worlds a thread steps (a sweep
    makes a world a run), so that worker threads do not pile up."""
    found = getattr(_local, "overlap", None)
    if found is None:
        found = _local.overlap = Overlap()
    return found
