"""``syncpath reproduce``: every experiment of thesis chapters 5 and 6, beside the thesis.

Also the curves of chapter 6 (their lengths) and of Figure 4.2 (Assumption 3).

>>> from pathlib import Path
>>> import syncpath.reproduce as rp
>>> out = Path("out/reproduce"); out.mkdir(parents=True, exist_ok=True)   # doctest: +SKIP
>>> data = rp.run(out, quick=True)                                         # doctest: +SKIP
>>> data["experiments"]["path_following"]["results"]["rows"][0]            # doctest: +SKIP

:func:`run` writes ``report.md``, ``reproduce.json`` and the figures into a directory;
:func:`main` is the command line (``syncpath reproduce [--out DIR] [--quick]``), which runs
into a temporary directory next to DIR and moves the files into DIR only on success. The
experiments are listed in :mod:`.experiments` (one module per thesis section), the
thesis's numbers in :mod:`.thesis_values`, the writers in :mod:`.report`. See
``docs/reproduce.md``.
"""

from __future__ import annotations

import argparse
import os
import platform
import shutil
import sys
import tempfile
import time
import traceback
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, NoReturn

__all__ = ["DEFAULT_OUT", "main", "run"]

#: Output directory of ``syncpath reproduce`` without ``--out``.
DEFAULT_OUT = "out/reproduce"


def _environment() -> dict[str, str]:
    import matplotlib
    import numba
    import numpy
    import scipy
    import sympy

    return {"python": platform.python_version(), "numpy": numpy.__version__,
            "scipy": scipy.__version__, "sympy": sympy.__version__,
            "numba": numba.__version__, "matplotlib": matplotlib.__version__}


def run(out_dir: Path, *, quick: bool = False,
        progress: Callable[[str], None] | None = print) -> dict[str, Any]:
    """Run every experiment and write ``report.md``, ``reproduce.json`` and the figures.

    Parameters
    ----------
    out_dir : Path
        An existing directory (the caller creates it); files of the same names are replaced.
    quick : bool
        Shorten every horizon to 1/10 (for CI); every table row and every figure is kept
        and the report is marked as a quick run.
    progress : callable, optional
        Called with one line per finished step, ``"[3/7] velocity synchronization (6.2.1)
        ... 4.2 s"``; ``None`` for silence.

    Returns
    -------
    dict
        The content of reproduce.json.

    Raises
    ------
    NotADirectoryError
        If ``out_dir`` is not an existing directory.
    """
    from . import experiments as xp
    from . import thesis_values as tv
    from .report import write_report

    out_dir = Path(out_dir)
    if not out_dir.is_dir():
        raise NotADirectoryError(f"{out_dir} is not an existing directory")
    from .. import __version__

    steps = len(xp.EXPERIMENTS) + 1
    results: dict[str, Any] = {}
    timing: dict[str, float] = {}
    start = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        for i, (label, fn) in enumerate(xp.EXPERIMENTS, start=1):
            t0 = time.perf_counter()
            exp = fn(out_dir, quick=quick)
            dt = time.perf_counter() - t0
            results[exp["key"]] = exp
            timing[exp["key"]] = dt
            if progress is not None:
                progress(f"[{i}/{steps}] {label} ... {dt:.1f} s")
        t0 = time.perf_counter()
        data: dict[str, Any] = {
            "title": "syncpath reproduce: thesis chapters 5 and 6 and Figure 4.2",
            "syncpath_version": __version__,
            "quick": bool(quick),
            "horizon_factor": xp.QUICK_FACTOR if quick else 1.0,
            "thesis_values": {
                "table_5_1": [r._asdict() for r in tv.TABLE_5_1],
                "table_5_2": [r._asdict() for r in tv.TABLE_5_2],
                "stated_lengths": [s._asdict() for s in tv.STATED_LENGTHS],
                "singular_band": tv.SINGULAR_BAND,
                "figure_4_2": tv.FIGURE_4_2,
                "claims": {k: q._asdict() for k, q in tv.CLAIMS.items()},
                "where": dict(tv.WHERE),
            },
            "experiments": results,
            "figures": [f["file"] for e in results.values() for f in e["figures"]],
            "environment": _environment(),
        }
        stray = sorted({" ".join(str(w.message).split()) for w in caught
                        if not w.category.__module__.startswith("numba")})
        if stray:
            data["python_warnings"] = stray
        data["timing_s"] = {**timing, "total": time.perf_counter() - start}
        data = write_report(out_dir, data)
    if progress is not None:
        progress(f"[{steps}/{steps}] report.md and reproduce.json ... "
                 f"{time.perf_counter() - t0:.1f} s")
    return data


# --------------------------------------------------------------------------- command line


class _UsageError(Exception):
    pass


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:
        raise _UsageError(message)


def _parser() -> _Parser:
    p = _Parser(prog="syncpath reproduce",
                description="Run every experiment of the thesis's chapters 5 and 6 (and check "
                            "the curves of Figure 4.2) and write "
                            "DIR/report.md, DIR/reproduce.json and the figures they refer to: "
                            "the thesis's numbers beside this project's, with the differences "
                            "explained.")
    p.add_argument("--out", default=DEFAULT_OUT, metavar="DIR",
                   help=f"output directory (default: {DEFAULT_OUT})")
    p.add_argument("--quick", action="store_true",
                   help="horizons shortened to 1/10 (every table row and figure kept; the "
                        "report is marked as a quick run)")
    return p


def _line(text: str) -> str:
    return " ".join(str(text).split())


def _error(text: str) -> None:
    print(f"error: {_line(text)}", file=sys.stderr, flush=True)


def _progress(text: str) -> None:
    print(text, file=sys.stderr, flush=True)


def _check_out(out: Path) -> str | None:
    """Why ``out`` cannot be the output directory, or None."""
    if out.exists() and not out.is_dir():
        return f"{out} exists and is not a directory"
    anc = out.absolute().parent
    while not anc.exists():
        anc = anc.parent
    if not anc.is_dir():
        return f"{anc} is not a directory"
    if not os.access(anc, os.W_OK | os.X_OK):
        return f"{anc} is not writable"
    if out.is_dir() and not os.access(out, os.W_OK | os.X_OK):
        return f"{out} is not writable"
    return None


def _install(tmp: Path, out: Path) -> list[str]:
    """Move the files of ``tmp`` into ``out`` (renaming ``tmp`` when ``out`` is new)."""
    names = sorted(p.name for p in tmp.iterdir())
    if not out.exists():
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o777 & ~umask)  # mkdtemp makes it private; it becomes ``out``
        try:
            os.replace(tmp, out)
            return names
        except OSError:
            out.mkdir(parents=True, exist_ok=True)
    clash = [n for n in names if (out / n).is_dir()]
    if clash:
        raise IsADirectoryError(f"{out / clash[0]} is a directory")
    for n in names:
        os.replace(tmp / n, out / n)
    return names


def main(argv: Sequence[str] | None = None) -> int:
    """``syncpath reproduce [--out DIR] [--quick]``.

    Runs everything into a temporary directory next to DIR and moves the files into DIR
    only when all of them were written; progress lines go to stderr.

    Returns
    -------
    int
        0 on success; 2 for invalid input (one ``error: ...`` line on stderr, nothing in
        DIR touched); 1 for an internal error; 130 when interrupted.
    """
    try:
        args = _parser().parse_args(list(sys.argv[1:] if argv is None else argv))
    except _UsageError as exc:
        _error(f"{exc} (see syncpath reproduce --help)")
        return 2
    except SystemExit as exc:  # --help
        return exc.code if isinstance(exc.code, int) else 0
    if not args.out.strip():
        _error("--out: expected a directory path, got an empty string")
        return 2
    out = Path(args.out)
    problem = _check_out(out)
    if problem is not None:
        _error(f"--out: {problem}")
        return 2
    parent = out.absolute().parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{out.absolute().name}.tmp-", dir=parent))
    except OSError as exc:
        _error(f"--out: cannot create a directory in {parent}: {exc.strerror or exc}")
        return 2
    debug = os.environ.get("SYNCPATH_DEBUG", "") not in ("", "0")
    try:
        try:
            data = run(tmp, quick=args.quick, progress=_progress)
        except KeyboardInterrupt:
            _error("interrupted")
            return 130
        except Exception as exc:
            if debug:
                traceback.print_exc()
            _error(f"internal error: {type(exc).__name__}: {exc}")
            return 1
        try:
            names = _install(tmp, out)
        except OSError as exc:
            _error(f"--out: cannot write into {out}: {exc.strerror or exc}")
            return 2
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)
    n_png = sum(1 for n in names if n.endswith(".png"))
    print(f"wrote {out}/report.md, {out}/reproduce.json and {n_png} figures"
          + (" (quick run: horizons / 10)" if data.get("quick") else "")
          + f" in {data['timing_s']['total']:.1f} s")
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
