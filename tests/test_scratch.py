"""Stack scratch arrays of the compiled kernels (syncpath.scratch)."""

from __future__ import annotations

import numpy as np
from numba import njit

from syncpath.scratch import CAPACITY, local1, local2, local3


@njit(cache=False)
def _fill_and_sum(n):
    """Sums of arrays filled in a loop; each iteration reuses its call sites' buffers."""
    total = 0.0
    for it in range(3):
        a = local1(n)
        b = local2(2, n)
        c = local3(2, 2, n)
        for i in range(n):
            a[i] = it + i
            for j in range(2):
                b[j, i] = 10.0 * (j + 1) + i
                for k in range(2):
                    c[j, k, i] = 100.0 * (j + 1) + 10.0 * k + i
        total += a.sum() + b.sum() + c.sum()
    return total


@njit(cache=False)
def _shapes(n):
    return local1(n).shape[0], local2(3, n).shape, local3(2, 3, n).shape


@njit(cache=False)
def _distinct(n):
    """Two call sites never share their buffer."""
    a = local1(n)
    b = local1(n)
    for i in range(n):
        a[i] = 1.0
        b[i] = 2.0
    return a.sum(), b.sum()


def _reference(n: int) -> float:
    total = 0.0
    for it in range(3):
        i = np.arange(n, dtype=float)
        total += (it + i).sum()
        total += sum((10.0 * (j + 1) + i).sum() for j in range(2))
        total += sum((100.0 * (j + 1) + 10.0 * k + i).sum() for j in range(2) for k in range(2))
    return total


def test_small_arrays_on_the_stack_and_large_ones_on_the_heap_hold_their_values():
    # n = 3 fits CAPACITY in every shape; n = 40 only in 1-D (2 x 40 > 64): the heap path
    for n in (1, 3, 16, 40, CAPACITY + 1):
        assert _fill_and_sum(n) == _reference(n)


def test_shapes_and_distinct_buffers():
    assert _shapes(4) == (4, (3, 4), (2, 3, 4))
    assert _shapes(CAPACITY) == (CAPACITY, (3, CAPACITY), (2, 3, CAPACITY))
    for n in (5, CAPACITY, 2 * CAPACITY):
        assert _distinct(n) == (float(n), 2.0 * n)
