"""How far a rigid motion computed in floating point moves a certificate's enclosure.

A certificate says each coordinate is within a radius of a proved configuration; moving the
coordinates (into the common frame, :mod:`locsolve.certify.gauge`, or onto the anchors,
:func:`align`) must grow that radius by what the motion mixes and rounds.
"""

from __future__ import annotations

import numpy as np

from locsolve.embed import kabsch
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


def align(X: np.ndarray, anchors, radius: float = 0.0) -> tuple[np.ndarray, float]:
    """X in the anchors' frame (:func:`locsolve.embed.align_to_anchors`) and the radius of the
    aligned coordinates, given ``radius`` for X: each within it of an exact rigid motion of
    the proved configuration (:func:`moved_radius`: the rotation's mixing
    of the coordinates, the rounding of the transform and the departure of the computed
    rotation from an orthogonal one)."""
    if not anchors:
        return X, radius
    idx = sorted(anchors)
    Y = np.array([anchors[i] for i in idx], dtype=float)
    q = X.shape[1]
    if len(idx) == 1:  # a translation: (X - X[i]) I + Y[0]
        out = X - X[idx[0]] + Y[0]
        return out, moved_radius(X, np.eye(q), radius, origin=X[idx[0]], shift=Y[0])
    R, t = kabsch(X[idx], Y)
    out = X @ R + t
    return out, moved_radius(X, R, radius, shift=t)
