"""Compile the simulator's engine in a second process while this one builds the scenario.

On empty compilation caches the first run of a scenario compiles two large units one after
the other: the agents' control law (:func:`syncpath.agent.kernels.control_callback`, made
while the agents are built) and the simulator's :func:`~syncpath.sim.loops.engine`
(compiled on the run's first call). The two are independent: the loops reach the law only
through its C callback's address, and the engine has one signature whatever the scenario
(:func:`engine_signature`). :func:`start` therefore compiles the engine in a child process
(``python -m syncpath.sim.compile_ahead``) while the caller builds its agents (first, if
the scenario has 4-DOF arms, the arm's generated kernels, which the caller needs right
after the law, then the engine, which it needs last), and
:meth:`Ahead.wait`, called before the run, waits for the child to finish: the engine is
then loaded from numba's disk cache (the same ``NUMBA_CACHE_DIR``, inherited by the child)
instead of being compiled on the critical path.

Nothing depends on the child for correctness: if it fails, is refused or has not started,
the caller compiles the engine itself as before. numba writes its cache files atomically
(a temporary file, then ``os.replace``), so a child ended early leaves no partial entry.
``SYNCPATH_COMPILE_AHEAD=off`` disables the child; it is also skipped when the engine is
already cached or the process may use a single CPU.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass

__all__ = ["ENV", "MODELS", "WAIT_LIMIT_S", "Ahead", "child_command", "engine_cached",
           "engine_signature", "start"]

#: Environment variable that disables the child process (``off``, ``0`` or ``no``).
ENV = "SYNCPATH_COMPILE_AHEAD"
#: Longest wait for the child (s); after it the caller compiles the engine itself.
WAIT_LIMIT_S = 600.0
#: Plant models whose kernels the child compiles before the engine when a scenario has them.
MODELS = ("arm4",)


def engine_signature() -> tuple:
    """The argument types of :func:`syncpath.sim.loops.engine` (the same for every run).

    Kept equal to the driver's arguments by a test (``tests/test_compile_ahead.py``): a
    run's engine must be compiled for exactly this signature.
    """
    from numba import types as t

    i8, f8 = t.int64, t.float64
    a1, i1 = t.Array(f8, 1, "C"), t.Array(i8, 1, "C")
    a2, i2 = t.Array(f8, 2, "C"), t.Array(i8, 2, "C")
    system = t.Tuple((i8, i8, i8, i8, t.UniTuple(i8, 9), i8))
    network = t.Tuple((*(i8,) * 10, f8))
    return (i8, system, system, i8, i8, t.UniTuple(i8, 9), i8, a1, a1, a1, i1, i1, f8, i8,
            i8, t.boolean, f8, f8, f8, a1, i2, f8, f8, a1, a2, a2, a2, i1, a2, i1, a1, a1,
            network, a1, i8, i8, i8, i8)


def engine_cached() -> bool:
    """Whether numba's disk cache holds the engine compiled for :func:`engine_signature`.

    Reads the engine's cache index (numba internals: any failure reads as "cached", so
    that no child is started on a guess).
    """
    try:
        from .loops import engine

        cache = engine._cache
        codegen = engine.targetctx.codegen()
        key = cache._index_key(engine_signature(), codegen)
        return key in cache._cache_file._load_index()
    except Exception:  # numba's internals changed: behave as before
        return True


def _enabled() -> bool:
    if os.environ.get(ENV, "").strip().lower() in ("off", "0", "no", "false"):
        return False
    try:
        cpus = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):  # pragma: no cover - not Linux
        cpus = os.cpu_count() or 1
    return cpus > 1


@dataclass
class Ahead:
    """A child process compiling the engine (see the module docstring).

    Attributes
    ----------
    process : subprocess.Popen
    started : float
        ``time.monotonic()`` at the start (s).
    """

    process: subprocess.Popen
    started: float

    def wait(self, limit: float = WAIT_LIMIT_S) -> bool:
        """Wait for the child, at most ``limit`` s in all; True if it compiled the engine.

        A child still running after the limit is ended (:meth:`stop`).
        """
        remaining = max(0.0, limit - (time.monotonic() - self.started))
        try:
            code = self.process.wait(timeout=remaining)
        except subprocess.TimeoutExpired:
            self.stop()
            return False
        return code == 0

    def stop(self) -> None:
        """End the child by its process id if it still runs, and reap it."""
        if self.process.poll() is not None:
            return
        try:
            os.kill(self.process.pid, signal.SIGTERM)
        except ProcessLookupError:  # pragma: no cover - ended meanwhile
            pass
        try:
            self.process.wait(timeout=10.0)
        except subprocess.TimeoutExpired:  # pragma: no cover - ignores SIGTERM
            os.kill(self.process.pid, signal.SIGKILL)
            self.process.wait(timeout=10.0)


def child_command(models: Sequence[str] = ()) -> list[str]:
    """The child's command line: this interpreter running this module, with the models of
    :data:`MODELS` among ``models`` (sorted, once each)."""
    return [sys.executable, "-m", __name__, *sorted(set(models) & set(MODELS))]


def start(models: Sequence[str] = (), argv: list[str] | None = None) -> Ahead | None:
    """Start compiling the engine in a child process, unless it is cached or disabled.

    Parameters
    ----------
    models : sequence of str
        The scenario's plant models; the child compiles those of :data:`MODELS` before the
        engine (the others are ignored).
    argv : list of str, optional
        The child's command (default: this interpreter running this module); for tests.

    Returns
    -------
    Ahead or None
        The child, or None when none was started (cached, disabled, one CPU, or the
        process could not be started).
    """
    if not _enabled() or (argv is None and engine_cached()):
        return None
    cmd = argv or child_command(models)
    try:
        proc = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL, env=os.environ.copy())
    except OSError:
        return None
    return Ahead(proc, time.monotonic())


def _compile(models: Sequence[str]) -> int:
    """The child: compile the kernels of the given plant models, then the engine for its
    signature, into numba's disk cache."""
    from .. import compile_cache

    compile_cache.configure_numba_cache()
    # the arm's kernels first: the caller needs them right after the law, the engine last
    if "arm4" in models:
        from ..plants.arm4_model import compile_arm4_kernels

        compile_arm4_kernels()
    from .loops import engine

    engine.compile(engine_signature())
    return 0


if __name__ == "__main__":  # pragma: no cover - run as the child process
    sys.exit(_compile(sys.argv[1:]))
