"""Results of a sweep on disk: part files per chunk, the manifest, ``sweep.parquet``.

Layout of the output directory::

    DIR/sweep.parquet          the table: one row per run (assembled at the end)
    DIR/heatmap-*.png          figures (:mod:`.figures`)
    DIR/.sweep/manifest.json   what the sweep is (base scenario, ranges, samples, chunks)
    DIR/.sweep/parts/NNNNNN.json   the rows of one finished chunk

Every file is written to a temporary name in its folder and renamed into place, so that an
interrupted sweep leaves only complete part files; re-running the same sweep into the same
directory skips the chunks whose part exists. Part files hold the rows as JSON (floats are
written with ``repr`` and read back bit for bit), so the table assembled from them is the
same whether or not the sweep was interrupted. A directory holding another sweep is
refused, never overwritten.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import math
import os
import tempfile
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from ..errors import SpecError

__all__ = ["FIXED_COLUMNS", "PartStore", "assemble", "fingerprint", "write_parquet"]

#: Columns of every table, in this order after ``run`` and the varied keys.
FIXED_COLUMNS = ("status", "error", "warnings")
TABLE = "sweep.parquet"
STATE = ".sweep"
FORMAT = 1


def _atomic_write(path: Path, data: bytes) -> None:
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


def fingerprint(manifest: Mapping[str, Any]) -> str:
    """A short hash of a manifest (the identity of a sweep)."""
    text = json.dumps(manifest, sort_keys=True, allow_nan=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _json_value(v: Any) -> Any:
    if isinstance(v, float) and not math.isfinite(v):
        return {"float": repr(v)}  # nan, inf, -inf
    return v


def _from_json(v: Any) -> Any:
    if isinstance(v, dict) and set(v) == {"float"}:
        return float(v["float"])
    return v


class PartStore:
    """The sweep state in ``DIR/.sweep``.

    Parameters
    ----------
    out : path
        The output directory (created if missing).
    manifest : mapping
        What the sweep is; a directory holding another sweep's manifest is refused.

    Raises
    ------
    SpecError
        Keyed ``--out``: DIR is a file, cannot be created, holds another sweep, or holds a
        ``sweep.parquet`` of unknown origin.
    """

    def __init__(self, out: str | os.PathLike[str], manifest: Mapping[str, Any]) -> None:
        self.out = Path(out)
        if self.out.exists() and not self.out.is_dir():
            raise SpecError(f"{self.out} exists and is not a directory", "--out")
        state = self.out / STATE
        self.parts = state / "parts"
        self.manifest_path = state / "manifest.json"
        mine = {"format": FORMAT, **manifest}
        if self.manifest_path.exists():
            try:
                old = json.loads(self.manifest_path.read_text(encoding="utf-8"))
            except (OSError, ValueError):
                raise SpecError(f"{self.out / STATE}/manifest.json is damaged (not readable "
                                "JSON), so the finished runs cannot be matched to this sweep; "
                                f"remove {self.out / STATE} to start over, or choose another "
                                "--out", "--out") from None
            if old != json.loads(json.dumps(mine)):
                raise SpecError(f"{self.out} holds another sweep (its {STATE}/manifest.json "
                                "differs: other scenario, ranges, samples or seed); choose "
                                f"another --out or remove {self.out / STATE}", "--out")
        elif (self.out / TABLE).exists():
            raise SpecError(f"{self.out / TABLE} exists but was not written by this sweep "
                            f"(no {STATE}/manifest.json); choose another --out", "--out")
        self._manifest = mine

    def ensure(self) -> None:
        """Create the directory and the manifest (on the first write, so that a sweep that
        fails before running anything leaves nothing behind)."""
        if self.manifest_path.exists():
            return
        try:
            self.parts.mkdir(parents=True, exist_ok=True)
            _atomic_write(self.manifest_path,
                          json.dumps(self._manifest, sort_keys=True, indent=1).encode())
        except OSError as exc:
            raise SpecError(f"cannot write into {self.out}: {exc.strerror or exc}",
                            "--out") from None

    def _part(self, index: int) -> Path:
        return self.parts / f"{index:06d}.json"

    def done(self) -> set[int]:
        """Chunks whose part file holds rows.

        A part that cannot be read back (damaged by hand or by the disk: parts are written
        atomically) is renamed to ``NNNNNN.json.corrupt`` and its chunk runs again.
        """
        out: set[int] = set()
        if not self.parts.is_dir():
            return out
        for p in self.parts.glob("*.json"):
            if not p.stem.isdigit():
                continue
            try:
                data = json.loads(p.read_text(encoding="utf-8"))
                ok = isinstance(data, list) and all(isinstance(r, dict) and "run" in r
                                                    for r in data)
            except (OSError, ValueError):
                ok = False
            if ok:
                out.add(int(p.stem))
            else:
                with contextlib.suppress(OSError):
                    p.replace(p.with_name(p.name + ".corrupt"))
        return out

    def write(self, index: int, rows: Sequence[Mapping[str, Any]]) -> None:
        """Store the rows of a finished chunk (atomically)."""
        self.ensure()
        data = [{k: _json_value(v) for k, v in r.items()} for r in rows]
        _atomic_write(self._part(index), json.dumps(data).encode())

    def rows(self, chunks: Iterable[int]) -> list[dict[str, Any]]:
        """The rows of the given chunks, in run order."""
        out: list[dict[str, Any]] = []
        for i in sorted(chunks):
            data = json.loads(self._part(i).read_text(encoding="utf-8"))
            out += [{k: _from_json(v) for k, v in r.items()} for r in data]
        out.sort(key=lambda r: r["run"])
        return out


def columns(rows: Sequence[Mapping[str, Any]], keys: Sequence[str]) -> list[str]:
    """Column order: run, the varied keys, status, error, warnings, then the figures in
    the order they first appear (run order)."""
    fixed = ["run", *keys, *FIXED_COLUMNS]
    seen = dict.fromkeys(fixed)
    for r in rows:
        for k in r:
            if k not in seen:
                seen[k] = None
    return list(seen)


def assemble(rows: Sequence[Mapping[str, Any]], keys: Sequence[str]) -> Any:
    """The sweep table as a ``pyarrow.Table`` with a fixed schema.

    ``run`` is int64, ``status``, ``error`` and ``warnings`` strings (null when empty),
    every other column float64 (null where a run has no such figure, e.g. an error row;
    NaN where the figure is None, e.g. no settling).
    """
    import pyarrow as pa

    cols = columns(rows, keys)
    arrays = []
    fields = []
    for c in cols:
        vals = [r.get(c) for r in rows]
        if c == "run":
            typ = pa.int64()
        elif c in FIXED_COLUMNS:
            typ = pa.string()
        else:
            typ = pa.float64()
        arrays.append(pa.array(vals, type=typ, from_pandas=False))
        fields.append(pa.field(c, typ))
    return pa.Table.from_arrays(arrays, schema=pa.schema(fields))


def write_parquet(table: Any, path: str | os.PathLike[str]) -> None:
    """Write a table to Parquet atomically."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    path = Path(path)
    sink = pa.BufferOutputStream()
    pq.write_table(table, sink)
    _atomic_write(path, sink.getvalue().to_pybytes())
