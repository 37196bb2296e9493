"""Interval enclosures of one-variable tapes (:mod:`.tape`), to find poles and domain ends.

:func:`tape_bounds` runs a tape in interval arithmetic; :func:`discontinuity` bisects
the pieces of an interval whose enclosure is not finite, to name a point near which an
expression may not be continuous (a pole between the points of a sampling grid).
"""

from __future__ import annotations

import math

import numpy as np

from .tape import (
    ABS,
    ADD,
    ATAN,
    CONST,
    EXP,
    LOG,
    MUL,
    POW,
    RECIP,
    SCALE,
    SINCOS,
    SINHCOSH,
    TAN,
    TANH,
    VAR,
    Tape,
)

__all__ = ["discontinuity", "tape_bounds"]



def _sin_bounds(lo: np.ndarray, hi: np.ndarray, shift: float) -> tuple[np.ndarray, np.ndarray]:
    """Range of sin(x + shift) over [lo, hi] (exact up to rounding)."""
    a, b = lo + shift, hi + shift
    fa, fb = np.sin(a), np.sin(b)
    low, high = np.minimum(fa, fb), np.maximum(fa, fb)
    two_pi = 2.0 * math.pi
    top = np.ceil((a - 0.5 * math.pi) / two_pi) * two_pi + 0.5 * math.pi  # first max >= a
    bottom = np.ceil((a + 0.5 * math.pi) / two_pi) * two_pi - 0.5 * math.pi
    high = np.where(top <= b, 1.0, high)
    low = np.where(bottom <= b, -1.0, low)
    return low, high


def tape_bounds(tape: Tape, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Enclosures of the expressions of a one-variable tape over intervals.

    Interval arithmetic over the tape (outward rounding is ignored: the enclosures are
    for detecting poles and domain violations, not for proofs).

    Parameters
    ----------
    tape : Tape
    lo, hi : ndarray, shape (n,)
        Intervals ``[lo, hi]`` of the variable.

    Returns
    -------
    flo, fhi : ndarray, shape (n_exprs, n)
        Bounds of the expressions; not finite (inf or NaN) where an expression may have a
        pole or leave its domain (log, power or square root of a negative number) in the
        interval.
    """
    n = lo.shape[0]
    L = np.full((tape.n_slots, n), np.nan)
    H = np.full((tape.n_slots, n), np.nan)
    with np.errstate(all="ignore"):
        for op, a, b, d in tape.code.tolist():
            al, ah = L[a], H[a]
            if op == VAR:
                L[d], H[d] = lo, hi
            elif op == CONST:
                L[d], H[d] = tape.consts[a], tape.consts[a]
            elif op == ADD:
                L[d], H[d] = al + L[b], ah + H[b]
            elif op == MUL:
                c = np.stack([al * L[b], al * H[b], ah * L[b], ah * H[b]])
                L[d], H[d] = np.min(c, axis=0), np.max(c, axis=0)
            elif op == SCALE:
                c = tape.consts[b]
                L[d], H[d] = (c * al, c * ah) if c >= 0 else (c * ah, c * al)
            elif op == RECIP:
                ok = (al > 0) | (ah < 0)
                L[d], H[d] = np.where(ok, 1.0 / ah, -np.inf), np.where(ok, 1.0 / al, np.inf)
            elif op == EXP:
                L[d], H[d] = np.exp(al), np.exp(ah)
            elif op == LOG:
                ok = al > 0
                L[d], H[d] = np.where(ok, np.log(al), np.nan), np.where(ok, np.log(ah), np.nan)
            elif op == POW:
                p = tape.consts[b]
                ok = al > 0 if p < 0 else al >= 0
                x, y = np.power(al, p), np.power(ah, p)
                L[d] = np.where(ok, np.minimum(x, y), np.nan)
                H[d] = np.where(ok, np.maximum(x, y), np.nan)
            elif op == SINCOS:
                L[d], H[d] = _sin_bounds(al, ah, 0.0)
                L[b], H[b] = _sin_bounds(al, ah, 0.5 * math.pi)
            elif op == SINHCOSH:
                L[d], H[d] = np.sinh(al), np.sinh(ah)
                ch = np.maximum(np.cosh(al), np.cosh(ah))
                L[b] = np.where((al <= 0) & (ah >= 0), 1.0, np.minimum(np.cosh(al), np.cosh(ah)))
                H[b] = ch
            elif op == TAN:
                pole = np.ceil((al - 0.5 * math.pi) / math.pi) * math.pi + 0.5 * math.pi
                ok = pole > ah
                L[d], H[d] = np.where(ok, np.tan(al), np.nan), np.where(ok, np.tan(ah), np.nan)
            elif op in (TANH, ATAN):
                f = np.tanh if op == TANH else np.arctan
                L[d], H[d] = f(al), f(ah)
            elif op == ABS:
                L[d] = np.where(al >= 0, al, np.where(ah <= 0, -ah, 0.0))
                H[d] = np.maximum(np.abs(al), np.abs(ah))
            else:
                L[d], H[d] = np.nan, np.nan
    return L[tape.outputs], H[tape.outputs]


def discontinuity(tape: Tape, a: float, b: float, *, n: int = 1024, depth: int = 48,
                  keep: int = 256) -> float | None:
    """A point of [a, b] near which one of the expressions of a one-variable tape may not
    be continuous.

    The interval is cut into ``n`` pieces; pieces whose enclosure (:func:`tape_bounds`) is
    not finite are bisected, up to ``depth`` times, keeping at most ``keep`` of them. An
    enclosure that stays infinite on a piece of width ``(b - a) / n / 2^depth`` marks a
    pole or a domain boundary; a continuous expression gives finite enclosures once the
    pieces are small enough (interval arithmetic overestimates by O(width)).

    Returns
    -------
    float or None
        The middle of such a piece, or None if every piece has a finite enclosure.
    """
    edges = np.linspace(a, b, n + 1)
    lo, hi = edges[:-1], edges[1:]
    for _ in range(depth + 1):
        flo, fhi = tape_bounds(tape, lo, hi)
        bad = ~np.all(np.isfinite(flo) & np.isfinite(fhi), axis=0)
        if not bad.any():
            return None
        lo, hi = lo[bad][:keep], hi[bad][:keep]
        mid = 0.5 * (lo + hi)
        if np.all(hi - lo <= 4.0 * np.spacing(np.maximum(np.abs(lo), np.abs(hi)))):
            break
        lo, hi = np.concatenate([lo, mid]), np.concatenate([mid, hi])
    return float(0.5 * (lo[0] + hi[0]))
