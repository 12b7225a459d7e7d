"""Run a shapec command in a child process and measure it: exit status, output, wall and CPU
time and peak resident memory (from ``os.wait4``), so tests can bound one case."""

from __future__ import annotations

import os
import resource
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

# The child writes its own /proc/self/status at exit: VmHWM is the peak of its own memory,
# while ru_maxrss from wait4 also counts the parent's memory at the fork (Linux keeps it
# across exec).
CLI = (
    "import atexit, os\n"
    "def _hwm():\n"
    "    try:\n"
    "        with open('/proc/self/status') as f, open(os.environ['SHAPEC_HWM'], 'w') as out:\n"
    "            out.write(f.read())\n"
    "    except OSError:\n"
    "        pass\n"
    "atexit.register(_hwm)\n"
    "from shapec.cli.main import run\n"
    "run()\n"
)


@dataclass
class Outcome:
    """What one bounded run did."""

    returncode: int
    stdout: str
    stderr: str
    seconds: float  # wall clock
    cpu_seconds: float  # user + system: the bound tests check (the machine is shared)
    peak_bytes: int  # the child's own peak resident set size (VmHWM)

    @property
    def first_line(self) -> str:
        return (self.stderr or self.stdout).splitlines()[0] if (self.stderr or self.stdout) else ""


def run_bounded(
    args: list[str], timeout: float = 30.0, cwd: Path | None = None, fsize: int | None = None
) -> Outcome:
    """``shapec ARGS`` in a child; killed (and reported as -9) after ``timeout`` seconds.

    ``fsize``: the child's largest file (RLIMIT_FSIZE, bytes), a full disk in miniature; its
    rerun analytics is then off and its home its own (analytics files under the limit can
    block rerun's save())."""
    with (
        tempfile.TemporaryFile() as out,
        tempfile.TemporaryFile() as err,
        tempfile.TemporaryDirectory() as scratch,
    ):
        hwm = Path(scratch) / "status"
        env = {**os.environ, "SHAPEC_HWM": str(hwm)}
        if fsize is not None:
            env.update(RERUN_ANALYTICS="0", XDG_DATA_HOME=scratch, XDG_CONFIG_HOME=scratch)

        def limit() -> None:
            if fsize is not None:
                resource.setrlimit(resource.RLIMIT_FSIZE, (fsize, fsize))

        start = time.perf_counter()
        proc = subprocess.Popen(
            [sys.executable, "-c", CLI, *args], stdout=out, stderr=err, cwd=cwd, env=env,
            preexec_fn=limit if fsize is not None else None,
        )  # fmt: skip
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
            _peak(hwm, usage.ru_maxrss * 1024),  # ru_maxrss: kilobytes on Linux
        )


def _peak(status: Path, fallback: int) -> int:
    """VmHWM from the child's own status (bytes), else ``fallback``."""
    try:
        for line in status.read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) * 1024
    except OSError:
        pass
    return fallback
