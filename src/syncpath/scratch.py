"""Scratch arrays on the stack for the compiled kernels.

Every right-hand-side evaluation of a closed loop works on a few dozen small arrays (the
plant's output jet, the curve's derivatives and frame, the decoupling matrix, ...). Made by
``np.empty`` each of them is a heap allocation with reference counting, about 50 ns on the
reference machine, which made allocation about half the cost of a unicycle's control law.
:func:`local1`, :func:`local2` and :func:`local3` give uninitialized float64 arrays of the
same type (``Array(float64, ndim, 'C')``) that live in the stack frame of the compiled
function that calls them (they are inlined), falling back to ``np.empty`` when the array is
larger than :data:`CAPACITY` elements.

Rules of use: only for scratch that does not outlive the calling function (never returned,
stored or captured), and never from Python (the frame is gone when the call returns). Each
call site reserves ``CAPACITY`` doubles of the caller's frame, once, however often a loop
runs through it.
"""

from __future__ import annotations

import numpy as np
from numba import carray, njit, types
from numba.core import cgutils
from numba.extending import intrinsic

__all__ = ["CAPACITY", "local1", "local2", "local3", "stack_f64"]

#: Elements of a stack scratch array (bigger arrays go to the heap).
CAPACITY = 64


@intrinsic
def stack_f64(typingctx, n):
    """Pointer to ``n`` (a literal int) uninitialized float64s in the caller's frame."""
    if not isinstance(n, types.IntegerLiteral):
        return None
    size = int(n.literal_value)

    def codegen(context, builder, signature, args):
        # alloca_once places the buffer in the function's entry block: one buffer per call
        # site for the whole call, not one per loop iteration
        return cgutils.alloca_once(builder, context.get_value_type(types.float64), size=size)

    return types.CPointer(types.float64)(n), codegen


@njit(inline="always")
def local1(n):
    """Uninitialized float64 array of shape (n,) (stack when n <= CAPACITY)."""
    if n <= CAPACITY:
        return carray(stack_f64(CAPACITY), (n,))
    return np.empty(n)


@njit(inline="always")
def local2(rows, cols):
    """Uninitialized float64 array of shape (rows, cols) (stack when small)."""
    if rows * cols <= CAPACITY:
        return carray(stack_f64(CAPACITY), (rows, cols))
    return np.empty((rows, cols))


@njit(inline="always")
def local3(a, b, c):
    """Uninitialized float64 array of shape (a, b, c) (stack when small)."""
    if a * b * c <= CAPACITY:
        return carray(stack_f64(CAPACITY), (a, b, c))
    return np.empty((a, b, c))
