#!/usr/bin/env python
"""Points of a generated network that nearly flip (issue 25).

    python scripts/study_near_flips.py [--cases 3:30:sparse,3d-40-one-flip-b] [--degree 6]

For each point with at most ``--degree`` measured neighbours, its mirror image through the
plane (3-D) or line (2-D) of each q of those neighbours, the rest of the truth held: by how
many range widths the mirror misses the point's other measured ranges at best.  0 is a second
configuration that the flip finder (``locsolve.flips``, points of exactly q neighbours) does not
name; a fraction of a width is a near-solution, a configuration that misses the ranges by less
than their noise, around which the search bisects deep before its contractions empty the boxes
(3-D 30 sparse, seed 1: point 0, 4 neighbours nearly coplanar, its mirror inside every range;
the least violation found in the half of the root with d(0, 12) below 0.44, where no solution
is, was 1.5e-3 squared units, a third of a range width).  The truth only: no solve.
"""

from __future__ import annotations

import argparse
import sys
from itertools import combinations
from pathlib import Path

from locsolve._threads import single_blas_thread

single_blas_thread()  # as the command line does (before numpy is imported)

import numpy as np  # noqa: E402

from locsolve.embed import reflect  # noqa: E402
from locsolve.flips import find_flips  # noqa: E402


def problem(case: str):
    """A case of bench_scale (DIM:N:KIND) or of bench_flips (its name)."""
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    if ":" in case:
        import bench_scale

        dim, size, *kind = case.split(":")
        return bench_scale.make(int(dim), int(size), kind[0] if kind else "radius")[0]
    import bench_flips
    from bench_scale import radius_for
    from locsolve.generate import network

    q, n, degree, seed = bench_flips.CASES[case]
    return network(n, q, radius=radius_for(n, q, degree), noise_distance=1e-3, seed=seed)


def near_flips(p, most: int) -> list[tuple[int, int, float, tuple[int, ...]]]:
    """(point, degree, miss in range widths, hinge) of each point of at most ``most``
    neighbours, its best mirror through q of them."""
    X, M = np.asarray(p.truth), p.measured
    q = X.shape[1]
    rows = []
    for i in range(len(X)):
        nb = np.flatnonzero(M[i])
        if not q <= len(nb) <= most:
            continue
        best: tuple[float, tuple[int, ...]] = (np.inf, ())
        for hinge in combinations(nb.tolist(), q):
            y = reflect(X, list(hinge), [i])[i]
            s = ((y - X[nb]) ** 2).sum(axis=1)
            lo, hi = p.lower[i, nb], p.upper[i, nb]
            miss = float((np.maximum(np.maximum(lo - s, s - hi), 0.0) / (hi - lo)).max())
            best = min(best, (miss, hinge))
        rows.append((i, len(nb), best[0], best[1]))
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cases", default="3:30:sparse,3d-40-one-flip-b")
    ap.add_argument("--degree", type=int, default=6, help="points of at most this many neighbours")
    args = ap.parse_args()
    for case in args.cases.split(","):
        p = problem(case)
        named = [f.points for f in find_flips(p.measured, p.dimension)]
        print(f"{case}: flips named {named}")
        for i, deg, miss, hinge in near_flips(p, args.degree):
            print(f"  point {i:3d}  {deg} neighbours  mirror through {hinge} misses by "
                  f"{miss:.3g} range widths")


if __name__ == "__main__":
    main()
