"""The curve record: the tuple of numbers through which a curve enters the compiled kernels.

The compiled geometry kernels (:mod:`.derivatives`, :mod:`.arc_length`, :mod:`.projection`,
:mod:`.path_jet`) are compiled once and cached on disk. A curve enters them as a tuple
of data, the *curve record* ``C`` built by :meth:`syncpath.geometry.Curve.record`:

====  ============  ==========================================================
 idx  name          content
====  ============  ==========================================================
  0   kind          0 ellipse (closed form), 1 piecewise polynomial, 2 compiled
  1   fn            address of a ``derivs`` callback (:data:`~syncpath.kernel_types.DERIVS_SIG`)
  2   p             dimension
  3   period        parameter period P
  4   length        curve length L (m)
  5   prm           address of the ellipse's (a, b, cx, cy)
  6-7 breaks, nb    address and length of the breakpoints of the piecewise polynomial
  8   coefs         address of its coefficients, (deg + 1, nseg, p), highest power first
  9   deg + 1
 10   nseg
 11   coarse_lam    address of the parameters of the coarse samples, (n,)
 12   coarse_pts    address of the coarse samples, (n, p)
 13   n             number of coarse samples
 14   cum           address of the arc length at lam_j = j P / M, (M + 1,)
 15   spd           address of |sigma'| there
 16   dspd          address of d|sigma'|/dlam there
 17   M + 1
 18   imp_kind      0 signed offset, 1 implicit function F(x, y) (planar)
 19   imp_fn        address of the implicit callback (:data:`~syncpath.kernel_types.IMPLICIT_SIG`)
====  ============  ==========================================================

The record holds only numbers: arrays enter by address and are viewed with
``numba.carray`` (no reference counting), which keeps passing a record cheap. The
:class:`~syncpath.geometry.Curve` that built the record keeps the arrays alive.

This module holds the views of the record's arrays (inlined into the kernels) and the
placeholder callbacks of a record without a ``derivs`` or implicit callback.
"""

from __future__ import annotations

from numba import carray, cfunc, njit

from ..kernel_types import DERIVS_SIG, IMPLICIT_SIG, as_fptr


@cfunc(DERIVS_SIG, cache=True)
def no_derivs(lam, out, nrows, p):  # pragma: no cover - placeholder callback, never called
    return


@cfunc(IMPLICIT_SIG, cache=True)
def no_implicit(x, y, out):  # pragma: no cover - placeholder callback, never called
    return


# --------------------------------------------------------------------------- record fields


@njit(cache=True, inline="always")
def _prm(C):
    return carray(as_fptr(C[5]), (4,))


@njit(cache=True, inline="always")
def _breaks(C):
    return carray(as_fptr(C[6]), (C[7],))


@njit(cache=True, inline="always")
def _coefs(C):
    return carray(as_fptr(C[8]), (C[9], C[10], C[2]))


@njit(cache=True, inline="always")
def _coarse_lam(C):
    return carray(as_fptr(C[11]), (C[13],))


@njit(cache=True, inline="always")
def _coarse_pts(C):
    return carray(as_fptr(C[12]), (C[13], C[2]))


@njit(cache=True, inline="always")
def _cum(C):
    return carray(as_fptr(C[14]), (C[17],))


@njit(cache=True, inline="always")
def _spd(C):
    return carray(as_fptr(C[15]), (C[17],))


@njit(cache=True, inline="always")
def _dspd(C):
    return carray(as_fptr(C[16]), (C[17],))
