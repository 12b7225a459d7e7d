"""``shapec replay FILE.rrd``: open a recording in the rerun viewer that ships with rerun-sdk.

Without a display the native viewer cannot start; the command says so in one line and points
at ``--web``, which serves the web viewer on 127.0.0.1 and prints its address.
"""

from __future__ import annotations

import contextlib
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Annotated, Any
from urllib.parse import quote

import typer

from shapec.errors import OptionError, ShapecError

LOOPBACK = "127.0.0.1"


def rerun_command() -> list[str]:
    """How to run the rerun CLI of this environment: the executable beside this Python, else
    one on PATH, else ``python -m rerun``."""
    beside = Path(sys.executable).with_name("rerun")
    if beside.is_file() and os.access(beside, os.X_OK):
        return [str(beside)]
    found = shutil.which("rerun")
    return [found] if found else [sys.executable, "-m", "rerun"]


def check_recording(path: Path) -> None:
    """Raise ShapecError unless ``path`` is a readable rerun recording."""
    if not path.exists():
        raise ShapecError(f"error: {path}: no such file")
    if not path.is_file():
        raise ShapecError(f"error: {path}: not a file")
    from rerun.chunk import RrdReader  # only this command pays for importing rerun

    try:
        recordings = RrdReader(path).recordings()
    except (RuntimeError, ValueError, OSError) as err:
        raise ShapecError(f"error: {path}: not a rerun recording ({err})") from None
    if not recordings:
        raise ShapecError(f"error: {path}: the file holds no recording")


def has_display(env: dict[str, str] | os._Environ[str]) -> bool:
    """Whether a native window can be opened (an X11 or Wayland display is set)."""
    return bool(env.get("DISPLAY") or env.get("WAYLAND_DISPLAY"))


def web_url(web_port: int, grpc_port: int) -> str:
    """The address of the served web viewer, already pointed at the recording's gRPC proxy."""
    proxy = quote(f"rerun+http://{LOOPBACK}:{grpc_port}/proxy", safe="")
    return f"http://{LOOPBACK}:{web_port}/?url={proxy}"


def free_port() -> int:
    """A loopback TCP port nobody listens on at the moment."""
    import socket

    with socket.socket() as sock:
        sock.bind((LOOPBACK, 0))
        return int(sock.getsockname()[1])


def _check_port(option: str, port: int) -> None:
    if not 1 <= port <= 65535:
        raise OptionError(option, f"a port lies in 1..65535, got {port}")


def run_rerun(args: list[str]) -> tuple[int, str]:
    """Run the rerun CLI with ``args`` until it exits; return its exit code and last error line.

    The CLI is a Python wrapper around the viewer binary, so it runs in its own process group
    and Ctrl-C (or SIGTERM) here ends the whole group: nothing is left serving. Its log goes to
    a temporary file, not a pipe, which a viewer left open for hours would fill and stall on.
    """
    stop = _Stop()
    previous = _on_signals(stop)  # before the child exists: a signal then still stops it
    with tempfile.TemporaryFile(mode="w+", encoding="utf-8", errors="replace") as log:
        proc: subprocess.Popen[bytes] | None = None
        try:
            proc = subprocess.Popen(
                [*rerun_command(), *args],
                stdin=subprocess.DEVNULL,
                stdout=log,
                stderr=subprocess.STDOUT,
                start_new_session=True,
            )
            stop.proc = proc
            if stop.requested:
                raise KeyboardInterrupt
            code = proc.wait()
        except KeyboardInterrupt:
            return 0, ""
        finally:
            _restore(previous)
            if proc is not None and proc.poll() is None:
                stop_group(proc)
        log.seek(0)
        return code, last_error(log.read())


class _Stop:
    """SIGTERM/SIGINT handler: interrupts the wait for the viewer, or, while the viewer is
    still being started, asks for it to be stopped as soon as it exists (a signal raised inside
    ``Popen`` would leave the new process group serving with nobody to end it)."""

    def __init__(self) -> None:
        self.proc: subprocess.Popen[bytes] | None = None
        self.requested = False

    def __call__(self, signum: int, frame: object) -> None:
        self.requested = True
        if self.proc is not None:
            raise KeyboardInterrupt


_SIGNALS = (signal.SIGTERM, signal.SIGINT)


def _on_signals(stop: _Stop) -> dict[int, Any]:
    """Let ``stop`` handle SIGTERM and SIGINT (main thread only); return the handlers replaced."""
    if threading.current_thread() is not threading.main_thread():
        return {}
    return {sig: signal.signal(sig, stop) for sig in _SIGNALS}


def _restore(previous: dict[int, Any]) -> None:
    for sig, handler in previous.items():
        signal.signal(sig, handler if handler is not None else signal.SIG_DFL)


def stop_group(proc: subprocess.Popen[bytes]) -> None:
    """End the process group ``proc`` leads (started with ``start_new_session``): SIGTERM,
    then SIGKILL for whatever is left, the wrapper's child too (the wrapper exiting first
    proves nothing about the viewer binary it started)."""
    with contextlib.suppress(ProcessLookupError):
        os.killpg(proc.pid, signal.SIGTERM)
    deadline = time.monotonic() + 5.0
    while time.monotonic() < deadline and _group_alive(proc):
        time.sleep(0.05)
    with contextlib.suppress(ProcessLookupError):
        os.killpg(proc.pid, signal.SIGKILL)
    with contextlib.suppress(subprocess.TimeoutExpired):
        proc.wait(timeout=5.0)


def _group_alive(proc: subprocess.Popen[bytes]) -> bool:
    proc.poll()  # reap the leader if it exited, so only live members keep the group
    try:
        os.killpg(proc.pid, 0)
    except ProcessLookupError:
        return False
    return True


def last_error(log: str) -> str:
    """The most telling line of a failed rerun's log: its last 'Error' line, else its last."""
    lines = [re.sub(r"\x1b\[[0-9;]*m", "", ln).strip() for ln in log.splitlines()]
    lines = [ln for ln in lines if ln]
    errors = [ln for ln in lines if ln.lower().startswith("error")]
    line = (errors or lines or [""])[-1]
    return line if len(line) <= 200 else line[:197] + "..."


def serve_web(path: Path, web_port: int, grpc_port: int) -> int:
    """Serve the web viewer with the recording on the loopback address until interrupted."""
    _check_port("--port", web_port)
    _check_port("--grpc-port", grpc_port)
    args = [str(path), "--web-viewer", "--bind", LOOPBACK, "--web-viewer-port", str(web_port)]
    args += ["--port", str(grpc_port)]
    print(f"serving {path}: open {web_url(web_port, grpc_port)} (Ctrl-C stops)", flush=True)
    code, why = run_rerun(args)
    if code:
        raise ShapecError(
            f"error: the rerun web viewer stopped with exit code {code}: {why} "
            f"(ports {web_port} and {grpc_port} must be free; see --port, --grpc-port)"
        )
    return 0


def open_native(path: Path) -> int:
    """Open the native viewer on the recording and wait until its window closes."""
    hint = f"serve it to a browser instead: shapec replay {path} --web"
    if not has_display(os.environ):
        raise ShapecError(
            "error: no display for the rerun viewer (neither DISPLAY nor WAYLAND_DISPLAY is "
            f"set); {hint}"
        )
    # A port of its own: on rerun's default port the command would hand the recording to any
    # viewer already listening there instead of opening one.
    code, why = run_rerun([str(path), "--bind", LOOPBACK, "--port", str(free_port())])
    if code:
        raise ShapecError(f"error: the rerun viewer failed to start ({why}); {hint}")
    return 0


def replay(
    file: Annotated[Path, typer.Argument(help="Recording (.rrd) written by shapec form.")],
    web: Annotated[
        bool,
        typer.Option("--web", help=f"Serve the web viewer on {LOOPBACK} instead of a window."),
    ] = False,
    port: Annotated[int, typer.Option("--port", help="--web: the web viewer's HTTP port.")] = 9090,
    grpc_port: Annotated[
        int | None,
        typer.Option(
            "--grpc-port", metavar="N",
            help="--web: the port the recording is streamed on (default: a free one).",
        ),
    ] = None,
) -> None:
    """Replay a recorded run in the rerun viewer.

    Example: shapec replay runs/cross-dam-s1/cross.rrd   (or --web without a display)
    """
    check_recording(file)
    grpc = grpc_port if grpc_port is not None else free_port()
    code = serve_web(file, port, grpc) if web else open_native(file)
    if code:
        raise typer.Exit(code)


def register(app: typer.Typer) -> None:
    app.command("replay")(replay)
