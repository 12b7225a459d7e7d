"""The Dask backend: send runs to an existing ``distributed`` scheduler (``--cluster ADDRESS``).

``distributed`` is an optional extra (``pip install 'shapec[cluster]'``), imported only here.
Each run is one task keyed by its run key; workers run ``execute_run`` exactly as local worker
processes do, so the rows are the same (wall-clock columns aside). Recordings are written by
the workers: on a real cluster the sweep folder must be on a file system they share.
"""

from __future__ import annotations

import contextlib
import socket
import ssl
import struct
import time
from collections.abc import Callable, Iterator, Sequence

from shapec.errors import OptionError, ShapecError
from shapec.experiments.spec import RunSpec
from shapec.experiments.table import LOST
from shapec.experiments.worker import Row, crashed_row, execute_run

#: Seconds the handshake may take in all (connect, TLS, the scheduler's first message).
HANDSHAKE_SECONDS = 5.0
#: Largest first message accepted from a scheduler (its handshake is about 100 bytes).
HANDSHAKE_BYTES = 1 << 16
_SCHEMES = ("tcp", "tls")


def split_address(address: str) -> tuple[str, str, int]:
    """(scheme, host, port) of ``[tcp://|tls://]HOST:PORT``, or an OptionError."""
    scheme, sep, rest = address.strip().partition("://")
    if not sep:
        scheme, rest = "tcp", address.strip()
    if scheme not in _SCHEMES:
        raise OptionError("--cluster", f"{address}: only tcp:// and tls:// scheduler addresses "
                          "are supported")  # fmt: skip
    host, colon, port = rest.rstrip("/").rpartition(":")
    host = host.strip("[]")
    digits = port.isascii() and port.isdigit() and len(port) <= 5
    if not colon or not host or not digits or not 0 < int(port) < 65536:
        raise OptionError("--cluster", f"expected [tcp://|tls://]HOST:PORT, got {address!r}")
    return scheme, host, int(port)


def _security(scheme: str, address: str) -> object | None:
    """distributed's Security for tls:// from the Dask config, or a clear refusal."""
    if scheme != "tls":
        return None
    from distributed.security import Security

    security = Security()  # reads distributed.comm.tls.* from the Dask config
    if security.get_connection_args("client").get("ssl_context") is None:
        raise OptionError("--cluster", f"{address}: tls:// needs the client's certificates in "
                          "the Dask config (distributed.comm.tls.ca-file, .client.cert, "
                          ".client.key; e.g. DASK_DISTRIBUTED__COMM__TLS__CA_FILE=...)")
    return security


def handshake(address: str, security: object | None = None,
              seconds: float = HANDSHAKE_SECONDS) -> None:  # fmt: skip
    """Check that a Dask scheduler listens at ``address``, within ``seconds`` in all.

    A scheduler speaks first: it sends its handshake (a frame count, frame lengths, then a
    msgpack map naming ``compression`` and ``pickle-protocol``) as soon as a client connects.
    An HTTP server says nothing (a timeout), another protocol says something else; both are
    one-line errors here, before distributed would read a length out of them (and try to
    allocate exabytes) or wait forever."""
    _, host, port = split_address(address)
    end = time.monotonic() + seconds
    try:
        raw = socket.create_connection((host, port), timeout=seconds)
    except OSError as err:
        raise ShapecError(f"error: --cluster: cannot reach a scheduler at {address}: "
                          f"{err.strerror or err}") from None  # fmt: skip
    try:
        sock: socket.socket = raw
        if security is not None:
            ctx = security.get_connection_args("client")["ssl_context"]  # type: ignore[attr-defined]
            sock = ctx.wrap_socket(raw, server_hostname=host)
        head = _read(sock, 16, end)
        frames, first = struct.unpack("<QQ", head)  # frames_nosplit length, then frame count
        if not 16 <= frames <= HANDSHAKE_BYTES or not 1 <= first <= 64:
            raise _not_dask(address, "its first message is not a Dask handshake")
        body = _read(sock, frames - 8, end)
        if b"compression" not in body or b"pickle-protocol" not in body:
            raise _not_dask(address, "its first message is not a Dask handshake")
    except TimeoutError:
        why = f"it said nothing within {seconds:g} s (an HTTP server?)"
        raise _not_dask(address, why) from None
    except ssl.SSLError as err:
        why = err.reason or str(err)
        raise ShapecError(f"error: --cluster: TLS with {address} failed: {why}") from None
    except ConnectionError:
        raise _not_dask(address, "it closed the connection") from None
    finally:
        raw.close()


def _read(sock: socket.socket, n: int, end: float) -> bytes:
    data = b""
    while len(data) < n:
        left = end - time.monotonic()
        if left <= 0:
            raise TimeoutError
        sock.settimeout(left)
        chunk = sock.recv(n - len(data))
        if not chunk:
            raise ConnectionResetError
        data += chunk
    return data


def _not_dask(address: str, why: str) -> ShapecError:
    return ShapecError(f"error: --cluster: {address} is not a Dask scheduler: {why}")


def check_cluster(address: str) -> object | None:
    """Refuse an address that is not a reachable Dask scheduler; its Security (tls://)."""
    try:
        import distributed  # noqa: F401
    except ImportError:
        raise ShapecError(
            "error: --cluster needs the optional dask extra: pip install 'shapec[cluster]'"
        ) from None
    scheme, _, _ = split_address(address)
    security = _security(scheme, address)
    handshake(address, security)
    return security


def _client(address: str) -> object:
    from distributed import Client

    security = check_cluster(address)
    try:
        return Client(address, timeout="10s", security=security)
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
                yield _failed(run, result)
            else:
                yield result
            fut.release()
    finally:
        # a no-op once all are done; a lost scheduler cannot cancel (its runs are gone anyway)
        with contextlib.suppress(Exception):
            client.cancel(list(futures))  # type: ignore[attr-defined]
        client.close()  # type: ignore[attr-defined]


def _failed(run: RunSpec, err: BaseException) -> Row:
    """A crashed row: KilledWorker means the run took its workers down (the run's fault);
    anything else (the scheduler lost, the connection closed, a cancelled task) is the
    infrastructure's, marked so that the next resume runs it again."""
    text = f"cluster: {type(err).__name__}: {err}"
    if type(err).__name__ == "KilledWorker":
        return crashed_row(run, text)
    return crashed_row(run, f"{LOST}{text}")
