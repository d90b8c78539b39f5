"""How far a rigid motion computed in floating point moves a certificate's enclosure.

A certificate says each coordinate is within a radius of a proved configuration; moving the
coordinates (into the common frame, :mod:`locsolve.certify.gauge`, or onto the anchors,
:mod:`locsolve.certify.certificate`) must grow that radius by what the motion mixes and rounds.
"""

from __future__ import annotations

import numpy as np

from locsolve.numerics import U


def moved_radius(X: np.ndarray, B: np.ndarray, radius: float, *, origin=None, shift=None,
                 zeroed: float = 0.0) -> float:
    """The radius of ``fl((X - origin) @ B + shift)`` (``origin``, ``shift`` rows, either
    omitted), given ``radius`` for X, about the exact rigid motion ``(Z - origin) Q + shift``
    of the proved configuration Z (Q the orthogonal matrix nearest B): each coordinate of X
    within ``radius`` of Z puts each moved coordinate within the returned bound of it.

    A rotation mixes coordinates: a per-coordinate radius r becomes at most r times the
    largest column sum of |B| (<= sqrt(q)).  Added: the rounding of the translations and of
    the product, the departure of the computed B from an orthogonal matrix, and ``zeroed``
    (coordinates set to a value they are within that much of)."""
    X = np.asarray(X, dtype=np.float64)
    B = np.asarray(B, dtype=np.float64)
    n, q = X.shape
    if n == 0 or not np.isfinite(radius):
        return float(radius)
    P = X if origin is None else X - origin
    D = float(np.abs(P).max()) + float(radius)  # bounds |Z - origin| too
    orth = float(np.abs(B.T @ B - np.eye(q)).sum())  # >= the spectral norm of B^T B - I
    mix = float(np.abs(B).sum(axis=0).max()) + orth
    # |fl((x - o) B) - (x - o) Q| <= q D (|B - Q| + (q + 2) u max|B|), |B - Q| <= |B^T B - I|
    rounding = q * D * (orth + 4 * (q + 2) * U * float(np.abs(B).max())) + 4 * U * D
    if shift is not None:  # the rounding of the sum: u of it, at most |P B| + |shift|
        top = float(np.abs(P @ B).max()) + float(np.abs(shift).max())
        rounding += 4 * U * top * (1 + 4 * (q + 2) * U)
    bound = (radius * mix + 2.0 * rounding + zeroed) * (1 + 8 * U)
    return float(np.nextafter(bound, np.inf))
