"""A wall-clock limit around one run: ``with time_limit(s): ...`` raises RunTimeout.

In a process's main thread (local worker processes, ``--workers 0``) it uses SIGALRM; in any
other thread (Dask runs tasks in worker threads) a watchdog thread raises the exception in the
running thread with ``PyThreadState_SetAsyncExc``. Both interrupt Python code only: a run stuck
inside one long C call is stopped when that call returns.
"""

from __future__ import annotations

import ctypes
import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from types import FrameType


class RunTimeout(BaseException):
    """The run went past its wall-clock limit.

    A BaseException, like KeyboardInterrupt, so a former's own ``except Exception`` cannot
    swallow it.
    """


@contextmanager
def time_limit(seconds: float | None) -> Iterator[None]:
    """Raise RunTimeout inside the block once ``seconds`` of wall time have passed."""
    if seconds is None or seconds <= 0:
        yield
        return
    on_main = threading.current_thread() is threading.main_thread()
    if on_main and hasattr(signal, "setitimer"):
        with _alarm(seconds):
            yield
    else:
        with _watchdog(seconds):
            yield


@contextmanager
def _alarm(seconds: float) -> Iterator[None]:
    def on_alarm(signum: int, frame: FrameType | None) -> None:
        raise RunTimeout(f"run exceeded its {seconds:g} s wall-clock limit")

    previous = signal.signal(signal.SIGALRM, on_alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


@contextmanager
def _watchdog(seconds: float) -> Iterator[None]:
    target = threading.get_ident()
    lock = threading.Lock()
    state = {"active": True, "fired": False}
    # No argtypes on purpose: pythonapi functions are shared objects; None passes NULL.
    set_async = ctypes.pythonapi.PyThreadState_SetAsyncExc

    def fire() -> None:
        with lock:
            if state["active"]:
                state["fired"] = True
                set_async(ctypes.c_ulong(target), ctypes.py_object(RunTimeout))

    timer = threading.Timer(seconds, fire)
    timer.daemon = True
    timer.start()
    try:
        yield
    finally:
        with lock:
            state["active"] = False
            fired = state["fired"]
        timer.cancel()
    if fired:
        # The exception may still be pending (not yet delivered): clear it so it cannot go off
        # later outside the block, and report the timeout here instead.
        set_async(ctypes.c_ulong(target), None)
        raise RunTimeout(f"run exceeded its {seconds:g} s wall-clock limit")
