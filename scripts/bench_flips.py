#!/usr/bin/env python
"""Flips in generated networks (issue 22): counts, proofs, seconds, and where the twins are.

    python scripts/bench_flips.py [--cases all|NAME,...] [--time-limit 60] [--json bench-flips.json]

Each case is a generated network (``locsolve.generate.network``, sigma = 1e-3 at +-3 sigma,
points uniform in the unit square/cube, the degree-targeted radius of bench_scale.py) at a seed
whose measured graph is connected, generically rigid and has the flips the case names.  For
each case: the flips (locsolve.flips), the solve's status, solutions, proven ones, boxes and
seconds (the flip analysis's share too), and for the truth and each of its 2^k flip twins
(built here by reflecting the moving points through the hinge's line or plane, not by the
solver) the solutions whose box holds it.  ``distinct`` says whether the truth and each twin
can be assigned different solutions.  The networks of :data:`MANY` (points of ``dimension``
neighbours on a rigid core: 2^9 and 2^12 twins) are solved twice, with the default
``flip_limit`` (each flip pinned, each solution standing for its twins) and with one above
their twins (enumerated).  Each case runs in its own process.
"""

from __future__ import annotations

import argparse
import itertools
import json
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from locsolve._threads import single_blas_thread

single_blas_thread()

import numpy as np  # noqa: E402

from bench_scale import radius_for  # noqa: E402

#: name: (dimension, points, mean degree, seed) (seeds found by scanning for the flips named)
CASES = {
    "3d-40-one-flip": (3, 40, 10.1, 23),
    "3d-40-one-flip-b": (3, 40, 10.1, 16),
    "3d-40-two-flips": (3, 40, 10.1, 10),
    "3d-40-near-flat": (3, 40, 10.1, 20),
    "2d-100-two-flips": (2, 100, 9.14, 9),
    "2d-100-point-and-cluster": (2, 100, 9.14, 5),
    "2d-20-bench-scale": (2, 20, 10.0, 0),
}


def reflect_own(T: np.ndarray, hinge, points) -> np.ndarray:
    """T with ``points`` mirrored through the affine hull of ``hinge`` (QR of its edges)."""
    H = T[list(hinge)]
    Q, _ = np.linalg.qr((H[1:] - H[0]).T)
    Y = T.copy()
    for i in points:
        v = T[i] - H[0]
        along = Q @ (Q.T @ v)
        Y[i] = H[0] + along - (v - along)
    return Y


def one(name: str, time_limit: float) -> dict:
    from locsolve.bnp import solve
    from locsolve.flips import find_flips
    from locsolve.generate import network

    q, n, degree, seed = CASES[name]
    p = network(n, q, radius=radius_for(n, q, degree), noise_distance=1e-3, seed=seed)
    t0 = time.perf_counter()
    flips = find_flips(p.measured, q)
    t_flips = time.perf_counter() - t0
    t0 = time.perf_counter()
    r = solve(p, time_limit=time_limit)
    seconds = time.perf_counter() - t0
    where = []
    for choice in itertools.product((0, 1), repeat=len(flips)):
        C = p.truth
        for f, c in zip(flips, choice):
            if c:
                C = reflect_own(C, f.hinge, f.points)
        s = ((C[:, None] - C[None]) ** 2).sum(-1)
        pad = 1e-9 * (1.0 + s)
        where.append([j for j, S in enumerate(r.solutions)
                      if ((s >= S.lower - pad) & (s <= S.upper + pad)).all()])
    distinct = _assignable(where)
    return {"case": name, "dim": q, "n": n, "seed": seed, "pairs": int(p.measured.sum() // 2),
            "flips": [{"points": list(f.points), "hinge": list(f.hinge)} for f in flips],
            "flip_seconds": t_flips, "status": str(r.status), "solutions": len(r.solutions),
            "proven": sum(s.single for s in r.solutions), "boxes": r.stats.boxes_total,
            "seconds": seconds, "twins_in": where, "distinct": distinct}


#: networks of many flips (tests/flip_cases.py: a generated core and points of ``dimension``
#: neighbours on it): (dimension, core points, leaves, radius, seed), solved with the default
#: flip_limit (pinned) and with a limit above their twins (enumerated)
MANY = {
    "2d-31-nine-leaves": (2, 22, 9, 0.45, 1),
    "2d-60-twelve-leaves": (2, 48, 12, 0.33, 2),
}


def one_many(name: str, time_limit: float) -> dict:
    """A network of :data:`MANY`: pinned and enumerated, and whether the truth's twin that
    keeps every pin (our reflections) is in a solution of the pinned search."""
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
    from flip_cases import with_leaves
    from locsolve.bnp import solve
    from locsolve.report import count_phrase, summary

    q, core, leaves, radius, seed = MANY[name]
    p = with_leaves(core, leaves, q, radius=radius, seed=seed)
    row: dict = {"case": name, "dim": q, "n": p.n, "pairs": int(p.measured.sum() // 2)}
    for mode, limit in (("pinned", 256), ("enumerated", 2 ** (leaves + 1))):
        t0 = time.perf_counter()
        r = solve(p, time_limit=time_limit, flip_limit=limit)
        C = p.truth
        for x in r.pins:
            if _side(C, x) < 0:
                f = r.ambiguities[x.flip]
                C = reflect_own(C, f.hinge, f.points)
        s = ((C[:, None] - C[None]) ** 2).sum(-1)
        pad = 1e-9 * (1.0 + s)
        held = any(((s >= S.lower - pad) & (s <= S.upper + pad)).all() for S in r.solutions)
        row[mode] = {"status": str(r.status), "solutions": len(r.solutions), "twins": r.twins,
                     "pins_proven": sum(r.pins_proven), "pins": len(r.pins),
                     "boxes": r.stats.boxes_total, "seconds": time.perf_counter() - t0,
                     "count": count_phrase(summary(r)), "truth_twin_held": held}
    return row


def _side(X: np.ndarray, pin) -> float:
    H = X[list(pin.hinge)]
    E = (H[1:] - H[0]).T
    det = [np.linalg.det(np.column_stack([E, X[v] - H[0]])) for v in (pin.moving, pin.rest)]
    return float(np.sign(det[0] * det[1]))


def _assignable(where: list[list[int]]) -> bool:
    """Whether each configuration can be given its own solution (a matching, by brute force:
    at most 2^k <= 16 configurations here)."""
    for pick in itertools.product(*where):
        if len(set(pick)) == len(pick):
            return True
    return False


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cases", default="all")
    ap.add_argument("--time-limit", type=float, default=60.0)
    ap.add_argument("--json", type=Path, default=Path("bench-flips.json"))
    ap.add_argument("--only", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.only:
        run = one_many if args.only in MANY else one
        print(json.dumps(run(args.only, args.time_limit)))
        return
    names = list(CASES) + list(MANY) if args.cases == "all" else args.cases.split(",")
    rows = []
    for name in names:
        out = subprocess.run([sys.executable, __file__, "--only", name, "--time-limit",
                              str(args.time_limit)], capture_output=True, text=True)
        row = (json.loads(out.stdout.strip().splitlines()[-1]) if out.returncode == 0 else
               {"case": name, "error": (out.stderr.strip().splitlines() or ["?"])[-1]})
        rows.append(row)
        print(json.dumps(row), flush=True)
    args.json.write_text(json.dumps({"rows": rows}, indent=2) + "\n")
    print(f"written: {args.json}")


if __name__ == "__main__":
    main()
