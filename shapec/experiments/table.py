"""The results table: a CSV file with one row per finished run, each row fsynced at once.

Why CSV and not Parquet: rows arrive one at a time and must be durable the moment they arrive;
CSV appends a line and fsyncs it, while Parquet files cannot be appended to without rewriting
(or a directory of one-row files). Even 100,000 runs make a CSV of a few tens of megabytes,
which pandas or ``read_rows`` load in about a second.

Every row is one physical line (text fields have their line breaks replaced), so a sweep killed
in the middle of a write leaves at most one partial last line; opening the table again cuts it
off, and that run is simply done again. The header is fixed when the file is made: statistics
without a column of their own go, as JSON, into the ``extra`` column. An exclusive lock keeps
two sweeps from writing the same table at once.
"""

from __future__ import annotations

import contextlib
import csv
import fcntl
import io
import json
import os
from collections.abc import Iterable, Iterator, Sequence
from pathlib import Path
from typing import Any, TextIO

from shapec.errors import ShapecError
from shapec.runs import atomic_write_text, write_error

#: The start of a crashed row's error when the infrastructure, not the run, failed (a
#: scheduler or worker lost): a resumed sweep runs such rows again by default.
LOST = "lost: "

#: The parameters and outcome of a run, in this order, at the start of every table.
FIXED_COLUMNS: tuple[str, ...] = (
    "key", "organism", "modules", "robots", "seed", "algo", "algo_label", "options",
    "placement", "status", "result", "completed", "error", "recording",
)  # fmt: skip
#: Wall-clock columns (machine dependent), at the end.
WALL_COLUMNS: tuple[str, ...] = ("wall_run_s", "wall_worker", "wall_finished_at")
JSON_COLUMNS = frozenset({"options", "placement", "extra"})
TEXT_COLUMNS = frozenset(
    {"key", "organism", "algo", "algo_label", "status", "result", "error", "recording",
     "wall_worker", "wall_finished_at"}
)  # fmt: skip


def table_columns(stats: Iterable[str]) -> list[str]:
    """The header of a new table whose runs report these statistics."""
    cols = list(FIXED_COLUMNS)
    cols += [s for s in dict.fromkeys(stats) if s not in cols and s not in WALL_COLUMNS]
    cols.append("extra")
    cols += WALL_COLUMNS
    return cols


class ResultsTable:
    """An open results CSV: the keys already in it, and ``append`` for new rows."""

    def __init__(self, path: Path, fh: TextIO, columns: list[str], rows: list[dict[str, Any]]):
        self.path = path
        self._fh = fh
        self.columns = columns
        self.rows = rows  # rows already in the file when it was opened

    @classmethod
    def open(cls, path: Path, columns: Sequence[str]) -> ResultsTable:
        """Open (or create with ``columns``) the table, repair a cut last line, lock it."""
        if not path.exists():
            buf = io.StringIO()
            csv.writer(buf, lineterminator="\n").writerow(columns)
            atomic_write_text(path, buf.getvalue())
        else:
            _check_header(path)  # before any repair: never cut a line off someone else's file
        _drop_partial_line(path)
        fh = path.open("a+", encoding="utf-8", newline="")
        try:
            fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            fh.close()
            raise ShapecError(f"error: {path} is being written by another sweep") from None
        try:
            header, rows = _parse(_text(path), path)  # "a+": rows still append at the end
        except ShapecError:
            fh.close()
            raise
        return cls(path, fh, header, rows)

    def done_keys(self, *, retry_failed: bool = False) -> set[str]:
        """Keys of runs already in the table (with ``retry_failed``: only the ``ok`` ones).

        A run the infrastructure lost (``lost_keys``) is never done: it runs again."""
        latest = {r["key"]: r for r in self.rows}
        lost = self.lost_keys()
        return {k for k, r in latest.items()
                if k not in lost and (not retry_failed or r.get("status") == "ok")}  # fmt: skip

    def lost_keys(self) -> set[str]:
        """Keys whose last row is a crash of the infrastructure (a scheduler or worker lost,
        ``error`` starting with ``lost: ``), not of the run itself."""
        latest = {r["key"]: r for r in self.rows}
        return {
            k for k, r in latest.items()
            if r.get("status") == "crashed" and str(r.get("error") or "").startswith(LOST)
        }  # fmt: skip

    def append(self, row: dict[str, Any]) -> None:
        """Write one row and make it durable (fsync) before returning.

        Written with one unbuffered write: a write that fails (a full disk) is cut off
        again at once, so the table ends with its last whole row, and is one line."""
        buf = io.StringIO()
        record = format_row(row, self.columns)
        csv.writer(buf, lineterminator="\n").writerow(record)
        data = buf.getvalue().encode("utf-8")
        fd = self._fh.fileno()
        size = os.fstat(fd).st_size
        try:
            view = memoryview(data)
            while view:
                view = view[os.write(fd, view) :]  # O_APPEND: always at the end
            os.fsync(fd)
        except OSError as err:
            with contextlib.suppress(OSError):
                os.ftruncate(fd, size)
            raise write_error(err, self.path) from None
        self.rows.append(parse_row(dict(zip(self.columns, record, strict=True))))

    def close(self) -> None:
        if not self._fh.closed:
            fcntl.flock(self._fh.fileno(), fcntl.LOCK_UN)
            self._fh.close()

    def __enter__(self) -> ResultsTable:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def format_row(row: dict[str, Any], columns: Sequence[str]) -> list[str]:
    """The CSV fields of ``row`` in ``columns`` order; unknown entries go to ``extra``."""
    known = set(columns)
    extra = {k: v for k, v in row.items() if k not in known and v is not None}
    if "extra" in known:
        merged = dict(row.get("extra") or {}) if isinstance(row.get("extra"), dict) else {}
        merged.update(extra)
        row = {**row, "extra": merged or None}
    return [_cell(row.get(c), json_column=c in JSON_COLUMNS) for c in columns]


def _cell(value: Any, *, json_column: bool) -> str:
    if value is None:
        return ""
    if json_column and not isinstance(value, str):
        value = json.dumps(value, sort_keys=True, separators=(",", ":"))
    if isinstance(value, float):
        return repr(value)  # round-trips exactly
    return " | ".join(str(value).splitlines())  # one physical line per row


def parse_row(record: dict[str, str]) -> dict[str, Any]:
    """Typed values back from CSV text; ``extra`` is merged into the row."""
    row: dict[str, Any] = {}
    for col, text in record.items():
        if col in JSON_COLUMNS:
            row[col] = json.loads(text) if text else {}
        elif col in TEXT_COLUMNS:
            row[col] = text or None
        else:
            row[col] = parse_scalar(text)
    for k, v in row.pop("extra", {}).items():
        row.setdefault(k, v)
    return row


def parse_scalar(text: str) -> Any:
    """'' -> None, True/False -> bool, then int, float, else the text."""
    if text == "":
        return None
    if text in ("True", "False"):
        return text == "True"
    for cast in (int, float):
        try:
            return cast(text)
        except ValueError:
            pass
    return text


def read_rows(path: Path) -> list[dict[str, Any]]:
    """Every row of a results table; for a key written twice (--retry-failed) the last one."""
    _, rows = _parse(_text(path), path)
    latest = {r["key"]: r for r in rows}
    return list(latest.values())


def _text(path: Path) -> str:
    """A table file's text, or a ShapecError saying why it cannot be read."""
    try:
        return path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise ShapecError(f"error: {path} is not a shapec results table (not UTF-8 text)") from None
    except OSError as err:
        raise ShapecError(f"error: cannot read {path}: {err.strerror}") from None


def _parse(text: str, path: Path) -> tuple[list[str], list[dict[str, Any]]]:
    lines = iter(csv.reader(io.StringIO(text)))
    header = next(lines, None)
    if not header or header[0] != "key":
        raise ShapecError(f"error: {path} is not a shapec results table (no 'key' column)")
    rows = []
    for n, rec in enumerate(lines, start=2):
        if len(rec) != len(header):
            raise ShapecError(f"error: {path}:{n}: row has {len(rec)} fields, not {len(header)}")
        try:
            rows.append(parse_row(dict(zip(header, rec, strict=True))))
        except json.JSONDecodeError as err:
            raise ShapecError(f"error: {path}:{n}: a JSON field does not parse: {err}") from None
    return header, rows


def _check_header(path: Path) -> None:
    try:
        with path.open("rb") as fh:
            first = fh.readline()
    except OSError as err:
        raise ShapecError(f"error: cannot read {path}: {err.strerror}") from None
    if first.split(b",")[0].rstrip(b"\r\n") != b"key":
        raise ShapecError(f"error: {path} is not a shapec results table (no 'key' column)")


def _drop_partial_line(path: Path) -> None:
    """Cut an unfinished last line (a write killed halfway) so the file ends with a newline."""
    with path.open("rb+") as fh:
        data = fh.read()
        if data and not data.endswith(b"\n"):
            fh.truncate(data.rfind(b"\n") + 1)
            fh.flush()
            os.fsync(fh.fileno())


def iter_tables(root: Path) -> Iterator[Path]:
    """``root`` itself if it is a table, else every ``results.csv`` below it (sorted)."""
    if root.is_file():
        yield root
    else:
        yield from sorted(root.rglob("results.csv"))
