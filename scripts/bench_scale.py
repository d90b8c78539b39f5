#!/usr/bin/env python
"""How bnp scales with the network size (issue 13).

    python scripts/bench_scale.py [--cases all|2d|large|3d|complete|sparse|flex|flips]
                                  [--time-limit 120] [--only DIM:N[:KIND]]
                                  [--json bench-scale.json]

Cases: 2-D networks of 20, 30, 50, 100 and 200 points at the radius that gives about 10
neighbours each (series *large*: 500 and 1000 points, beyond the generator's own limit, up to
the most points a region-by-region solve takes), complete 2-D graphs of 20, 30 and 50 points,
3-D networks of 10, 20, 30 and 50 points at about 12 neighbours each (10 points: the complete
graph, 9 each), the 3-D networks of 10, 20 and 30 points of the earlier radius formula
(*sparse*: 5.2, 8.2 and 9.7 neighbours; each case the first seed from 0 whose network is
connected and generically rigid), the issue's 3-D 30 points at about 8 neighbours with two
points of degree 3 (*flips*: the first such seed, 13, 7.8 neighbours), and one
2-D network of 200 points at about 6 neighbours that is not rigid (solved by its
components).  The radius is the one at which the exact fraction of pairs within it
(:func:`near_fraction`) gives that many neighbours on average.  Points uniform in the unit \
square/cube, ranges value +- 3
sigma with sigma = 1e-3 (locsolve.generate.network), default options and a time limit.

Each case runs in its own process (its peak memory is that process's maximum resident set),
after the size check the command line makes without --force (a refused case is reported so).
Reports pairs, status, solutions (for a network solved by components: its components and the
points they determine), boxes, sweeps, seconds, ms per sweep, peak memory, and the exponent of
the cost per sweep between successive sizes of a series (log ratio of ms/sweep over log ratio
of n).  Writes one JSON file and prints a table.
"""

from __future__ import annotations

import argparse
import json
import math
import resource
import subprocess
import sys
import time
from pathlib import Path

from locsolve._threads import single_blas_thread

single_blas_thread()  # as the command line does (before numpy is imported)

from rich.console import Console  # noqa: E402
from rich.table import Table  # noqa: E402

SERIES = {
    "2d": [(2, n, "radius") for n in (20, 30, 50, 100, 200)],
    "large": [(2, n, "radius") for n in (500, 1000)],
    "complete": [(2, n, "complete") for n in (20, 30, 50)],
    "3d": [(3, n, "radius") for n in (10, 20, 30, 50)],
    "sparse": [(3, n, "sparse") for n in (10, 20, 30)],
    "flex": [(2, 200, "flex")],
    "flips": [(3, 30, "flips")],
}


def near_fraction(r: float, q: int) -> float:
    """P(|U - V| <= r) for U, V uniform in the unit square (q = 2) or cube (q = 3), r <= 1:
    the exact distance distributions (square: pi r^2 - 8 r^3 / 3 + r^4 / 2; cube:
    4 pi r^3 / 3 - 3 pi r^4 / 2 + 8 r^5 / 5 - r^6 / 6; both checked against 2 million seeded
    pairs to 3 decimals)."""
    if q == 2:
        return math.pi * r * r - 8.0 / 3.0 * r ** 3 + r ** 4 / 2.0
    return 4.0 * math.pi / 3.0 * r ** 3 - 1.5 * math.pi * r ** 4 + 1.6 * r ** 5 - r ** 6 / 6.0


def radius_for(n: int, q: int, degree: float) -> float:
    """The sensing radius at which a point has ``degree`` neighbours on average (boundary
    effects included: the exact fraction of pairs within r); 2 (every pair: the square's and
    the cube's diameters are sqrt 2 and sqrt 3) where even r = 1 gives fewer."""
    target = degree / (n - 1)
    if target >= near_fraction(1.0, q):
        return 2.0
    lo, hi = 0.0, 1.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if near_fraction(mid, q) < target else (lo, mid)
    return 0.5 * (lo + hi)


def sparse_radius(n: int, q: int, degree: float) -> float:
    """The earlier bench's radius (a ball's volume fraction with 15 % / 20 % added for the
    boundary): fewer neighbours than ``degree`` in small 3-D networks, where the cube's
    boundary cuts more (3-D 10, 20, 30: 5.2, 8.2 and 9.7 neighbours for 12)."""
    if q == 2:
        return 1.15 * math.sqrt(degree / ((n - 1) * math.pi))
    return 1.2 * (degree / ((n - 1) * 4.0 / 3.0 * math.pi)) ** (1.0 / 3.0)


def network(n: int, q: int, **kw):
    """``locsolve.generate.network`` up to the most points a solve takes: the generator stops
    at ``MAX_NODES`` (the whole-box limit, 200 points), a network reduced region by region is
    solved up to ``limits.MAX_REGION_POINTS``."""
    from unittest import mock

    from locsolve import generate, scenario_limits
    from locsolve.bnp.limits import MAX_REGION_POINTS

    most = max(scenario_limits.MAX_NODES, MAX_REGION_POINTS)
    with mock.patch.object(scenario_limits, "MAX_NODES", most):
        return generate.network(n, q, **kw)


def make(q: int, n: int, kind: str):
    from locsolve.graph import is_connected, rigidity

    if kind == "complete":
        return network(n, q, noise_distance=1e-3, seed=0), 0, None
    degree = {"radius": 10.0 if q == 2 else 12.0, "sparse": 12.0, "flex": 6.0, "flips": 8.0}[kind]
    radius = min((sparse_radius if kind == "sparse" else radius_for)(n, q, degree), 2.0)
    for seed in range(200):
        p = network(n, q, radius=radius, noise_distance=1e-3, seed=seed)
        rigid = rigidity(p.measured, q).rigid
        if kind == "flex" and not rigid:
            return p, seed, radius
        if kind in ("radius", "sparse") and rigid and is_connected(p.measured):
            return p, seed, radius
        if kind == "flips" and rigid and is_connected(p.measured) and \
                int((p.measured.sum(axis=1) == q).sum()) == 2:  # two points of degree q: flips
            return p, seed, radius
    raise RuntimeError(f"no network for {q}-D, {n} points, {kind}")


def one(q: int, n: int, kind: str, time_limit: float) -> dict:
    """Solve one case in this process; the row."""
    from locsolve.bnp import solve
    from locsolve.bnp.limits import check_size
    from locsolve.errors import ProblemSizeError

    p, seed, radius = make(q, n, kind)
    base = {"dim": q, "n": n, "kind": kind, "seed": seed, "radius": radius,
            "pairs": int(p.measured.sum() // 2)}
    try:  # as the command line does without --force
        check_size(p)
    except ProblemSizeError as e:
        return dict(base, status="refused", error=str(e))
    t0 = time.perf_counter()
    r = solve(p, time_limit=time_limit)
    dt = time.perf_counter() - t0
    st = r.stats
    row = {**base, "status": str(r.status),
           "solutions": len(r.solutions), "boxes": st.boxes_total, "empty": st.boxes_empty,
           "sweeps": st.reductions, "seconds": dt,
           "ms_per_sweep": 1e3 * dt / max(st.reductions, 1),
           "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
           "stop_reason": r.stop_reason}
    if r.components is not None:
        solved = [c for c in r.components if c.solved]
        row["components"] = len(r.components)
        row["solved_components"] = len(solved)
        row["component_solutions"] = [len(c.solutions) for c in solved]
        row["determined"] = int(sum(r.determined()))
    return row


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cases", default="all", help="all, or a comma list of " + ", ".join(SERIES))
    ap.add_argument("--time-limit", type=float, default=120.0)
    ap.add_argument("--json", type=Path, default=Path("bench-scale.json"))
    ap.add_argument("--only", help="DIM:N[:KIND]: solve one case in this process, print its row")
    args = ap.parse_args()
    if args.only:
        parts = args.only.split(":")
        kind = parts[2] if len(parts) > 2 else "radius"
        print(json.dumps(one(int(parts[0]), int(parts[1]), kind, args.time_limit)))
        return
    names = list(SERIES) if args.cases == "all" else args.cases.split(",")
    rows = []
    for name in names:
        prev = None
        for q, n, kind in SERIES[name]:
            out = subprocess.run([sys.executable, __file__, "--only", f"{q}:{n}:{kind}",
                                  "--time-limit", str(args.time_limit)],
                                 capture_output=True, text=True)
            if out.returncode != 0:
                row = {"dim": q, "n": n, "kind": kind, "status": "error",
                       "error": (out.stderr.strip().splitlines() or ["?"])[-1]}
            else:
                row = json.loads(out.stdout.strip().splitlines()[-1])
                if row["status"] == "refused":
                    pass
                elif prev is not None and row["sweeps"] and prev["sweeps"]:
                    row["exponent"] = (math.log(row["ms_per_sweep"] / prev["ms_per_sweep"])
                                       / math.log(row["n"] / prev["n"]))
                if row["status"] != "refused":
                    prev = row
            row["series"] = name
            rows.append(row)
            print(json.dumps(row), flush=True)
    t = Table(title="bnp scaling (generated networks, sigma = 1e-3, default options)")
    cols = ["series", "dim", "n", "pairs", "status", "solutions", "boxes", "sweeps", "seconds",
            "ms/sweep", "peak MB", "exponent"]
    for c in cols:
        t.add_column(c, justify="right")
    for r in rows:
        if r["status"] in ("error", "refused"):
            t.add_row(r["series"], str(r["dim"]), str(r["n"]), str(r.get("pairs", "")),
                      r["status"] + ": " + r["error"][:40], *[""] * 7)
            continue
        sols = str(r["solutions"])
        if "components" in r:
            sols = (f"{r['solved_components']} comp. ({r['determined']}/{r['n']} pts), "
                    f"{sum(r['component_solutions'])} sol.")
        exp = f"{r['exponent']:.2f}" if "exponent" in r else ""
        t.add_row(r["series"], str(r["dim"]), str(r["n"]), str(r["pairs"]), r["status"], sols,
                  str(r["boxes"]), str(r["sweeps"]), f"{r['seconds']:.1f}",
                  f"{r['ms_per_sweep']:.1f}", f"{r['peak_mb']:.0f}", exp)
    Console(width=200).print(t)
    args.json.write_text(json.dumps({"rows": rows}, indent=2) + "\n")
    print(f"written: {args.json}")


if __name__ == "__main__":
    main()
