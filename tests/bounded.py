"""Run a shapec command in a child process and measure it: exit status, output, wall and CPU
time and peak resident memory (from ``os.wait4``), so tests can bound one case."""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

CLI = "from shapec.cli.main import run; run()"


@dataclass
class Outcome:
    """What one bounded run did."""

    returncode: int
    stdout: str
    stderr: str
    seconds: float  # wall clock
    cpu_seconds: float  # user + system: the bound tests check (the machine is shared)
    peak_bytes: int  # the child's peak resident set size

    @property
    def first_line(self) -> str:
        return (self.stderr or self.stdout).splitlines()[0] if (self.stderr or self.stdout) else ""


def run_bounded(args: list[str], timeout: float = 30.0, cwd: Path | None = None) -> Outcome:
    """``shapec ARGS`` in a child; killed (and reported as -9) after ``timeout`` seconds."""
    with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err:
        start = time.perf_counter()
        proc = subprocess.Popen([sys.executable, "-c", CLI, *args], stdout=out, stderr=err, cwd=cwd)
        while True:
            pid, status, usage = os.wait4(proc.pid, os.WNOHANG)
            if pid:
                break
            if time.perf_counter() - start > timeout:
                proc.kill()
                pid, status, usage = os.wait4(proc.pid, 0)
                break
            time.sleep(0.02)
        seconds = time.perf_counter() - start
        proc.returncode = os.waitstatus_to_exitcode(status)  # Popen must not wait again
        out.seek(0)
        err.seek(0)
        return Outcome(
            proc.returncode,
            out.read().decode("utf-8", "replace"),
            err.read().decode("utf-8", "replace"),
            seconds,
            usage.ru_utime + usage.ru_stime,
            usage.ru_maxrss * 1024,  # kilobytes on Linux
        )
