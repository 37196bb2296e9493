"""Curvature and the Frenet indicator from sampled derivatives of a curve (vectorized).

The wedge ``|sigma' ^ sigma''|`` and the unsigned curvature, and the normalized Gram
determinant of ``sigma', ..., sigma^(p-1)`` whose zeros are where the Frenet condition
fails (used by :mod:`.checks`).
"""

from __future__ import annotations

import numpy as np


def _curvature_terms(d1: np.ndarray, d2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Squared speed and the (signed in the plane) wedge ``|sigma' ^ sigma''|``, shape (n,)."""
    sp2 = np.einsum("ij,ij->i", d1, d1)
    p = d1.shape[1]
    if p == 2:
        wedge = d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]
    elif p == 3:
        wedge = np.linalg.norm(np.cross(d1, d2), axis=1)
    else:
        g = np.einsum("ij,ij->i", d1, d2)
        wedge = np.sqrt(np.maximum(sp2 * np.einsum("ij,ij->i", d2, d2) - g * g, 0.0))
    return sp2, wedge


def _abs_curvature(d1: np.ndarray, d2: np.ndarray) -> np.ndarray:
    """Unsigned curvature (1/m), ``inf`` where sigma' = 0; shape (n,)."""
    sp2, wedge = _curvature_terms(d1, d2)
    with np.errstate(divide="ignore", invalid="ignore"):
        k = np.abs(wedge) / sp2**1.5
    k[~np.isfinite(k)] = np.inf
    return k


def _gram(D: np.ndarray, ell: float) -> np.ndarray:
    """Normalized Gram determinant of sigma', ..., sigma^(p-1), shape (n,).

    Parameters
    ----------
    D : ndarray, shape (m+1, n, p), m >= p-1
        Derivatives of sigma.
    ell : float
        Length scale L / 2 pi (m).
    """
    p = D.shape[2]
    spd = np.linalg.norm(D[1], axis=1)
    bad = spd <= 0.0
    spd = np.where(bad, 1.0, spd)
    if p == 3:
        _, wedge = _curvature_terms(D[1], D[2])
        G = (ell * wedge / spd**3) ** 2
    else:
        U = np.stack([D[k] * (ell ** (k - 1) / spd**k)[:, None] for k in range(1, p)], axis=2)
        R = np.linalg.qr(U, mode="r")  # U: (n, p, p-1), R: (n, p-1, p-1)
        G = np.prod(np.diagonal(R, axis1=1, axis2=2) ** 2, axis=1)
    G = np.where(bad | ~np.isfinite(G), 0.0, G)
    return G
