"""What a sweep varies: the ``--vary KEY=START:STOP:N`` ranges (and ``KEY=START:STOP``
with ``--random``), parsed and checked; :mod:`.keys` resolves the keys against the scenario.

A KEY is a dotted path into the scenario file, e.g. ``agents.vehicle.initial_state.0``
(``initial_state[0]`` is accepted too: :func:`normalize_key`). A range is a
:class:`Range`; every problem is a :class:`~syncpath.errors.SpecError` naming the
``--vary`` option.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from ..errors import SpecError

__all__ = ["Range", "normalize_key", "parse_vary", "vary_ranges"]


@dataclass(frozen=True)
class Range:
    """One varied key.

    Attributes
    ----------
    key : str
        Normalized dotted key (indexes as ``.0``).
    start, stop : float
        Bounds of the range (in the key's unit).
    n : int or None
        Grid points (``numpy.linspace(start, stop, n)``); None with ``--random`` only.
    values : tuple of float or None
        Explicit grid values instead of a range (Python API), in the given order.
    """

    key: str
    start: float
    stop: float
    n: int | None = None
    values: tuple[float, ...] | None = None

    @property
    def size(self) -> int:
        """Number of grid values of this key (without building them)."""
        if self.values is not None:
            return len(self.values)
        assert self.n is not None
        return self.n

    def grid(self) -> list[float]:
        """The grid values of this key."""
        if self.values is not None:
            return list(self.values)
        assert self.n is not None
        if self.n == 1:
            return [self.start]
        step = (self.stop - self.start) / (self.n - 1)
        out = [self.start + i * step for i in range(self.n)]
        out[-1] = self.stop
        return out

    def to_json(self) -> dict[str, Any]:
        return {"key": self.key, "start": self.start, "stop": self.stop, "n": self.n,
                "values": None if self.values is None else list(self.values)}


_INDEX = re.compile(r"\[(-?\d+)\]")


def normalize_key(key: str) -> str:
    """``a.b[0]`` -> ``a.b.0``; surrounding blanks removed."""
    return _INDEX.sub(r".\1", key.strip())


def _number(text: str, what: str, where: str) -> float:
    try:
        x = float(text)
    except ValueError:
        x = math.nan
        ok = False
    else:
        ok = math.isfinite(x)
    if not ok:
        raise SpecError(f"expected {what} as a finite number, got {text.strip()!r}", where)
    return x


def _check_bounds(key: str, start: float, stop: float, n: int | None, where: str) -> None:
    if not math.isfinite(stop - start):
        raise SpecError(f"the range {start:g}:{stop:g} of {key} is too wide: STOP - START "
                        "overflows float64", where)
    if n is None or n > 1:
        if not start < stop:
            raise SpecError(f"expected START < STOP for {key}, got {start:g}:{stop:g} (write "
                            f"the range from low to high; a single value is V:V:1)", where)
    elif start != stop:
        raise SpecError(f"N = 1 is the single value START, so STOP must equal START; got "
                        f"{start:g}:{stop:g}:1 for {key} (write {start:g}:{start:g}:1)", where)


def parse_vary(text: str, *, random: bool = False) -> Range:
    """Parse one ``KEY=START:STOP:N`` (``KEY=START:STOP`` with ``--random``).

    Parameters
    ----------
    text : str
        The ``--vary`` option's value.
    random : bool
        The sweep draws ``--random N`` samples: the range takes no N (the number of
        samples is ``--random``'s).

    Returns
    -------
    Range

    Raises
    ------
    SpecError
        Keyed ``--vary``: no ``=``, not three numbers (two with ``random``), N not an
        integer >= 1, START > STOP.
    """
    where = "--vary"
    form = "KEY=START:STOP" + ("" if random else ":N")
    if not isinstance(text, str) or "=" not in text:
        raise SpecError(f"expected {form}, e.g. agents.vehicle.initial_state.0=0.5:0.7:11, got "
                        f"{text!r}", where)
    key, _, rng = text.partition("=")
    key = normalize_key(key)
    if not key:
        raise SpecError(f"expected {form}: the KEY before '=' is empty in {text!r}", where)
    parts = rng.split(":")
    if random and len(parts) == 3:
        raise SpecError(f"expected {form} with --random (the number of samples is "
                        f"--random's N), got {key}={rng.strip()}; drop the "
                        f"':{parts[2].strip()}'", where)
    if len(parts) not in ((2,) if random else (3,)):
        raise SpecError(f"expected {form} for {key}, got {rng!r}"
                        + ("" if random else " (N = number of grid points)"), where)
    start = _number(parts[0], "START", where)
    stop = _number(parts[1], "STOP", where)
    n: int | None = None
    if len(parts) == 3:
        try:
            n = int(parts[2])
        except ValueError:
            n = 0
        if n < 1 or str(n) != parts[2].strip().lstrip("+"):
            raise SpecError(f"expected N, the number of grid points, as an integer >= 1 for "
                            f"{key}, got {parts[2].strip()!r}", where)
    _check_bounds(key, start, stop, n if not random else None, where)
    return Range(key, start, stop, n)


def vary_ranges(vary: Mapping[str, Any] | Sequence[str], *, random: bool = False) -> list[Range]:
    """The ranges of a sweep from the CLI strings or the Python mapping.

    Parameters
    ----------
    vary : sequence of str or mapping
        ``["KEY=START:STOP:N", ...]``, or ``{KEY: (START, STOP, N)}``, ``{KEY: "START:STOP:N"}``
        or ``{KEY: [v1, v2, ...]}`` (explicit grid values) for a grid; ``KEY=START:STOP``,
        ``{KEY: (START, STOP)}`` or ``{KEY: "START:STOP"}`` with ``random`` (no N: the
        number of samples is ``random``).
    random : bool
        The ranges of random samples instead of a grid.

    Returns
    -------
    list of Range

    Raises
    ------
    SpecError
        For a malformed range or a key given twice.
    """
    out: list[Range] = []
    if isinstance(vary, Mapping):
        for key, spec in vary.items():
            where = f"vary[{key!r}]"
            if isinstance(spec, str):
                out.append(parse_vary(f"{key}={spec}", random=random))
                continue
            if not isinstance(spec, Sequence) or isinstance(spec, str | bytes):
                raise SpecError("expected (START, STOP, N), \"START:STOP:N\" or a list of "
                                f"values, got {spec!r}", where)
            nums = list(spec)
            if any(isinstance(x, bool) or not isinstance(x, int | float) or not math.isfinite(x)
                   for x in nums):
                raise SpecError(f"expected finite numbers, got {spec!r}", where)
            if random and isinstance(spec, tuple) and len(spec) == 3:
                raise SpecError("expected (START, STOP) with random (the number of samples "
                                f"is random's), got {spec!r}", where)
            if isinstance(spec, tuple) and len(spec) == (2 if random else 3):
                n = None
                if len(spec) == 3:
                    if (isinstance(spec[2], float) and not spec[2].is_integer()) or spec[2] < 1:
                        raise SpecError(f"expected N, the number of grid points, as an "
                                        f"integer >= 1, got {spec[2]!r}", where)
                    n = int(spec[2])
                start, stop = float(spec[0]), float(spec[1])
                _check_bounds(key, start, stop, n if not random else None, where)
                out.append(Range(normalize_key(key), start, stop, n))
            elif isinstance(spec, list) and not random:
                if not nums:
                    raise SpecError("expected at least one value", where)
                vals = tuple(float(x) for x in nums)
                out.append(Range(normalize_key(key), min(vals), max(vals), len(vals), vals))
            else:
                raise SpecError(("expected (START, STOP)" if random else
                                 "expected a tuple (START, STOP, N) or a list of values")
                                + f", got {spec!r}", where)
    else:
        if isinstance(vary, str):
            vary = [vary]
        if not isinstance(vary, Sequence) or not all(isinstance(v, str) for v in vary):
            raise SpecError("expected a mapping {KEY: (START, STOP, N)} or a list of "
                            f"'KEY=START:STOP:N' strings, got {vary!r}", "vary")
        out = [parse_vary(v, random=random) for v in vary]
    if not out:
        raise SpecError("expected at least one --vary KEY=START:STOP:N", "--vary")
    seen: set[str] = set()
    for r in out:
        if r.key in seen:
            raise SpecError(f"{r.key} is varied twice", "--vary")
        seen.add(r.key)
    return out
