"""The runs of a sweep: the grid of the ranges or uniform random samples in them.

Runs are numbered from 0. A grid is the product of the ranges' grids in the order the keys
were given, the last key varying fastest; ``random`` draws ``n`` points uniformly in the box
of the ranges with NumPy's default generator seeded by ``seed``, so the same command gives
the same runs on every machine.
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from ..errors import SpecError
from .spec import Range

__all__ = ["MAX_RUNS", "points"]

#: Largest number of runs of one sweep.
MAX_RUNS = 10_000_000


def points(ranges: list[Range], random: int | None = None, seed: int = 0
           ) -> list[tuple[float, ...]]:
    """The varied values of every run, in run order.

    Parameters
    ----------
    ranges : list of Range
    random : int, optional
        Number of uniform random samples instead of the grid.
    seed : int
        Seed of the random samples.

    Returns
    -------
    list of tuple of float
        One tuple per run, one value per range (in the ranges' units).

    Raises
    ------
    SpecError
        For a sweep of more than :data:`MAX_RUNS` runs, or a bad ``random``/``seed``.
    """
    if random is not None:
        if isinstance(random, bool) or not isinstance(random, int) or random < 1:
            raise SpecError(f"expected a number of runs >= 1, got {random!r}", "--random")
        if random > MAX_RUNS:
            raise SpecError(f"{random} runs; at most {MAX_RUNS}", "--random")
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            raise SpecError(f"expected an integer >= 0, got {seed!r}", "--seed")
        rng = np.random.default_rng(seed)
        lo = np.array([r.start for r in ranges])
        hi = np.array([r.stop for r in ranges])
        u = rng.random((random, len(ranges)))
        pts = lo + u * (hi - lo)
        return [tuple(float(x) for x in row) for row in pts]
    n = math.prod(r.size for r in ranges)  # counted before any grid is built
    if n > MAX_RUNS:
        raise SpecError(f"the grid has {n} runs; at most {MAX_RUNS} (fewer points per key, or "
                        "--random N)", "--vary")
    return [tuple(p) for p in itertools.product(*(r.grid() for r in ranges))]
