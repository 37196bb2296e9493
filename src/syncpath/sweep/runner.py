"""Running the chunks of a sweep on Dask (``dask.distributed``), with progress.

By default a ``LocalCluster`` of worker processes (one thread each, one per core unless
``workers`` says otherwise), every server of it bound to 127.0.0.1 on free ports; with
``scheduler`` the sweep connects to an existing scheduler (``tcp://HOST:PORT``) and fails
fast when it cannot be reached. The task function is :func:`syncpath.sweep.batch.run_chunk`
and its arguments are plain data, so an external worker needs only the installed package.
Every finished chunk is written to its part file at once (:class:`~.results.PartStore`); an
interruption (Ctrl-C) cancels what is pending and closes the cluster, and the next run with
the same output directory starts from the chunks that are missing.
"""

from __future__ import annotations

import contextlib
import gc
import logging
import os
import re
import socket
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from typing import Any, TextIO

from ..errors import SpecError
from .batch import Chunk, ChunkResult

__all__ = ["CONNECT_TIMEOUT", "MAX_HANDSHAKE_BYTES", "MAX_LOCAL_WORKERS", "Progress",
           "check_address", "client", "execute", "probe_scheduler"]

#: Seconds to wait for an external scheduler before giving up.
CONNECT_TIMEOUT = 5.0
#: Most worker processes of a local cluster (each is a Python process with the kernels).
MAX_LOCAL_WORKERS = 256

_ADDRESS = re.compile(r"(?:(?P<scheme>[a-z]+)://)?(?P<host>\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9.\-_]+)"
                      r":(?P<port>\d+)")


def check_address(address: str) -> str:
    """Normalize a scheduler address to ``tcp://HOST:PORT``.

    Raises
    ------
    SpecError
        Keyed ``--scheduler`` for anything but ``[tcp://]HOST:PORT`` with a port in 1..65535.
    """
    text = address.strip() if isinstance(address, str) else ""
    m = _ADDRESS.fullmatch(text)
    if not m:
        raise SpecError(f"expected a Dask scheduler address tcp://HOST:PORT (e.g. "
                        f"tcp://127.0.0.1:8786), got {address!r}", "--scheduler")
    scheme = m["scheme"] or "tcp"
    if scheme != "tcp":
        raise SpecError(f"unsupported protocol {scheme!r} in {address!r}; expected "
                        "tcp://HOST:PORT", "--scheduler")
    port = int(m["port"])
    if not 1 <= port <= 65535:
        raise SpecError(f"port {port} out of range 1..65535 in {address!r}", "--scheduler")
    host = m["host"].strip("[]")
    try:  # a host name must be one the resolver accepts (labels of 1 to 63 characters)
        host.encode("idna")
    except UnicodeError:
        raise SpecError(f"invalid host name {m['host']!r} in {address!r} (labels of 1 to 63 "
                        "letters, digits or hyphens)", "--scheduler") from None
    return f"tcp://{m['host']}:{port}"


#: Largest first message accepted from a scheduler (bytes). Dask's handshake, the first
#: message a scheduler sends, is a small dict (compression, pickle protocol, versions):
#: about 100 bytes.
MAX_HANDSHAKE_BYTES = 1 << 16


def probe_scheduler(address: str, timeout: float = CONNECT_TIMEOUT) -> None:
    """Check that a Dask scheduler's handshake arrives from ``address`` (``tcp://HOST:PORT``).

    A Dask scheduler sends its handshake as soon as a connection is accepted: Dask's TCP
    framing, an 8-byte little-endian length followed by that many bytes. A server of
    another protocol either waits for a request (an HTTP dashboard, say) or sends something
    else, and Dask's client would then read its bytes as frames of any length, waiting as
    long as the server holds the connection. So the first message is read here, bounded in
    size and in time, before the client is made.

    Raises
    ------
    SpecError
        Keyed ``--scheduler``: nothing listens, the server sends nothing or not a whole
        first message in ``timeout`` s, or a first message too long for a handshake.
    """
    hostport = address.removeprefix("tcp://")
    host, _, port = hostport.rpartition(":")
    deadline = time.monotonic() + timeout
    not_dask = f"the server at {address}"

    def read(sock: socket.socket, n: int) -> bytes:
        got = b""
        while len(got) < n:
            left = deadline - time.monotonic()
            if left <= 0:
                raise TimeoutError
            sock.settimeout(left)
            chunk = sock.recv(n - len(got))
            if not chunk:
                break
            got += chunk
        return got

    try:
        with socket.create_connection((host.strip("[]"), int(port)), timeout=timeout) as sock:
            try:
                prelude = read(sock, 8)
            except TimeoutError:
                raise SpecError(f"{not_dask} sent nothing within {timeout:g} s: not a Dask "
                                "scheduler (is it the dashboard's HTTP port? the scheduler's "
                                "is 8786 by default)", "--scheduler") from None
            if len(prelude) < 8:
                raise SpecError(f"{not_dask} closed the connection: not a Dask scheduler",
                                "--scheduler")
            size = int.from_bytes(prelude, "little")
            if not 0 < size <= MAX_HANDSHAKE_BYTES:
                raise SpecError(f"{not_dask} is not a Dask scheduler (its first message "
                                f"announces {size} bytes; a scheduler's handshake has about "
                                "100)", "--scheduler")
            try:
                body = read(sock, size)
            except TimeoutError:
                body = None
            if body is None or len(body) < size:
                raise SpecError(f"{not_dask} is not a Dask scheduler (it sent only part of a "
                                f"{size}-byte first message within {timeout:g} s)",
                                "--scheduler")
    except OSError as exc:
        raise SpecError(f"cannot reach a Dask scheduler at {address} within {timeout:g} s "
                        f"({type(exc).__name__}); start one with `dask scheduler` or check "
                        "the address", "--scheduler") from None


def _collect_quietly() -> None:
    """Collect garbage with the hook for errors raised in ``__del__`` silenced."""
    hook = sys.unraisablehook
    sys.unraisablehook = lambda _unraisable: None
    try:
        gc.collect()
    finally:
        sys.unraisablehook = hook


def _quiet() -> None:
    for name in ("distributed", "distributed.nanny", "distributed.scheduler",
                 "distributed.worker", "distributed.core", "distributed.comm",
                 "distributed.utils_perf", "bokeh", "tornado"):
        logging.getLogger(name).setLevel(logging.CRITICAL)


@contextlib.contextmanager
def client(scheduler: Any = None, workers: int | None = None,
           timeout: float = CONNECT_TIMEOUT) -> Iterator[Any]:
    """A ``distributed.Client``: on a new local cluster, or on ``scheduler``.

    Parameters
    ----------
    scheduler : str or distributed.Client, optional
        Address of an existing scheduler, or a client to use as is (not closed here).
    workers : int, optional
        Worker processes of the local cluster (default: the machine's cores).
    timeout : float
        Seconds to wait for an external scheduler.

    Raises
    ------
    SpecError
        Keyed ``--scheduler`` (malformed or unreachable) or ``--workers``.
    """
    try:
        import distributed
    except ImportError:  # pragma: no cover - the sweep extra is installed with dev
        raise SpecError("syncpath sweep needs dask.distributed and pyarrow: pip install "
                        "'syncpath[sweep]'") from None
    _quiet()
    if scheduler is not None and not isinstance(scheduler, str):
        yield scheduler
        return
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)
                                or not 1 <= workers <= MAX_LOCAL_WORKERS):
        raise SpecError(f"expected a number of worker processes in [1, {MAX_LOCAL_WORKERS}] "
                        f"(one process each), got {workers!r}", "--workers")
    if scheduler is not None:
        if workers is not None:
            raise SpecError("--workers sets the size of the local cluster; with --scheduler "
                            "the cluster's own workers run the sweep", "--workers")
        address = check_address(scheduler)
        probe_scheduler(address, timeout)
        failure = None
        try:
            c = distributed.Client(address, timeout=timeout, set_as_default=False)
        except (OSError, TimeoutError) as exc:
            failure = (f"cannot reach a Dask scheduler at {address} within {timeout:g} s "
                       f"({type(exc).__name__}); start one with `dask scheduler` or check "
                       "the address")
        except Exception as exc:  # a server that answers, but not in Dask's protocol
            failure = (f"the server at {address} is not a Dask scheduler (its reply failed "
                       f"Dask's handshake: {type(exc).__name__})")
        if failure is not None:
            _collect_quietly()  # the half-made client's __del__ would print a traceback
            raise SpecError(failure, "--scheduler")
        try:
            yield c
        finally:
            c.close(timeout=10)
        return
    import dask

    n = workers or os.cpu_count() or 1
    # everything on loopback; the HTTP servers (health, metrics) on free ports. Two of
    # Dask's defaults for workers slow a run down by a third: the statistical profiler (a
    # stack sample every 10 ms) and MALLOC_TRIM_THRESHOLD_ = 65536, which fixes glibc's
    # mmap threshold, so that every array over 128 KiB (a run's output rows) is mapped and
    # unmapped, page faults included, each time. Both off (the workers get the
    # configuration and environment at their start).
    with dask.config.set({"distributed.worker.profile.enabled": False,
                          "distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None}):
        cluster = distributed.LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                           host="127.0.0.1", dashboard_address="127.0.0.1:0",
                                           worker_dashboard_address="127.0.0.1:0",
                                           silence_logs=logging.CRITICAL)
    c = distributed.Client(cluster, set_as_default=False)
    try:
        yield c
    finally:
        with contextlib.suppress(Exception):
            c.close(timeout=10)
        with contextlib.suppress(Exception):
            cluster.close(timeout=20)


class Progress:
    """A one-line progress bar on a terminal, a line per tenth elsewhere.

    Parameters
    ----------
    total : int
        Runs of the sweep.
    done : int
        Runs already finished (resumed).
    stream : file, optional
        Default ``sys.stderr``; None disables the display.
    """

    def __init__(self, total: int, done: int = 0, stream: TextIO | None = sys.stderr) -> None:
        self.total, self.done, self.errors = total, done, 0
        self.stream = stream
        self.start = time.monotonic()
        self.first = done
        self.tty = bool(stream is not None and getattr(stream, "isatty", lambda: False)())
        self._next_line = 0.0
        if stream is not None and done:
            stream.write(f"sweep: {done} of {total} runs already done, resuming\n")
            stream.flush()

    def update(self, runs: int, errors: int) -> None:
        """Record ``runs`` more finished runs, ``errors`` of them failed."""
        self.done += runs
        self.errors += errors
        if self.stream is None:
            return
        frac = self.done / self.total if self.total else 1.0
        elapsed = time.monotonic() - self.start
        rate = (self.done - self.first) / elapsed if elapsed > 0 else 0.0
        eta = (self.total - self.done) / rate if rate > 0 else float("nan")
        text = (f"{self.done}/{self.total} runs ({100 * frac:.0f} %), {self.errors} errors, "
                f"{_clock(elapsed)} elapsed, eta {_clock(eta)}")
        if self.tty:
            bar = "#" * int(30 * frac)
            self.stream.write(f"\rsweep [{bar:<30}] {text}")
            if self.done >= self.total:
                self.stream.write("\n")
        elif frac >= self._next_line or self.done >= self.total:
            self.stream.write(f"sweep: {text}\n")
            self._next_line = min(1.0, (int(frac * 10) + 1) / 10)
        self.stream.flush()


def _clock(seconds: float) -> str:
    if not seconds == seconds or seconds == float("inf"):
        return "-"
    s = round(seconds)
    if s >= 3600:
        return f"{s // 3600}:{s // 60 % 60:02d}:{s % 60:02d}"
    return f"{s // 60}:{s % 60:02d}"


def execute(dask_client: Any, chunks: Sequence[Chunk], on_result: Callable[[ChunkResult], None],
            prefix: str = "syncpath-sweep") -> None:
    """Run chunks on the cluster; ``on_result`` is called in this process as each ends.

    On any exception (including KeyboardInterrupt) the pending tasks are cancelled before
    it propagates; what ``on_result`` stored stays.
    """
    from distributed import as_completed

    from .batch import run_chunk

    futures = [dask_client.submit(run_chunk, ch, key=f"{prefix}-{ch.index}", pure=False,
                                  retries=0) for ch in chunks]
    by_key = {f.key: ch for f, ch in zip(futures, chunks, strict=True)}
    try:
        for fut in as_completed(futures, loop=dask_client.loop):
            try:
                res = fut.result()
            except Exception as exc:  # the worker died (e.g. a crash in compiled code)
                res = failed_chunk(by_key[fut.key], exc)
            on_result(res)
            fut.release()
    finally:
        with contextlib.suppress(Exception):
            dask_client.cancel([f for f in futures if not f.done()])


def failed_chunk(chunk: Chunk, exc: BaseException) -> ChunkResult:
    """Error rows for every run of a chunk whose task failed as a whole."""
    from .batch import _row

    line = " ".join(str(exc).split())
    msg = (f"internal error: the task running runs {chunk.runs[0][0]}..{chunk.runs[-1][0]} "
           f"failed ({type(exc).__name__}: {line})")
    return ChunkResult(chunk.index, [_row(r, chunk.keys, v, "error", msg) for r, v in chunk.runs])
