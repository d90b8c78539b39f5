#!/usr/bin/env python
"""How bnp scales with the network size.

    python scripts/bench_scale.py [--sizes 6,10,15,20,30] [--dims 2,3] [--time-limit 60]
                                  [--json bench-scale.json]

For each size and dimension: a generated rigid network (locsolve.generate.network, seeded;
points in the unit square/cube, every pair closer than the radius measured, ranges
value +- 3 sigma with sigma = 1e-3), solved with the default options. Prints boxes, sweeps,
seconds, seconds per box and per sweep, and the projection combinations per sweep; the
per-sweep cost is compared with n^3 across sizes.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from rich.console import Console
from rich.table import Table

from locsolve.bnp import solve
from locsolve.bnp.limits import sweep_entries
from locsolve.bnp.limits import combinations_count
from locsolve.generate import network
from locsolve.graph import rigidity


def rigid_network(n, q, seed):
    """The first seed from ``seed`` whose network is generically rigid."""
    radius = {2: 0.6, 3: 0.8}.get(q, 1.0) if n >= 10 else None
    for s in range(seed, seed + 50):
        p = network(n, q, radius=radius, noise_distance=1e-3, seed=s)
        if rigidity(p.measured, q).rank == rigidity(p.measured, q).required:
            return p, s
    raise RuntimeError(f"no rigid network for n={n}, q={q}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", default="6,10,15,20,30")
    ap.add_argument("--dims", default="2,3")
    ap.add_argument("--time-limit", type=float, default=60.0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", type=Path, default=Path("bench-scale.json"))
    args = ap.parse_args()
    rows = []
    for q in map(int, args.dims.split(",")):
        for n in map(int, args.sizes.split(",")):
            entries = sweep_entries(n, q)
            if entries > 5e7:
                rows.append({"n": n, "dim": q, "status": "skipped", "combinations":
                             combinations_count(n, q), "entries": entries})
                continue
            p, seed = rigid_network(n, q, args.seed)
            t0 = time.perf_counter()
            r = solve(p, time_limit=args.time_limit)
            dt = time.perf_counter() - t0
            st = r.stats
            rows.append({"n": n, "dim": q, "seed": seed, "pairs": int(p.measured.sum() // 2),
                         "status": r.status, "solutions": len(r.solutions),
                         "boxes": st.boxes_total, "empty": st.boxes_empty,
                         "sweeps": st.reductions, "seconds": dt,
                         "seconds_per_box": dt / max(st.boxes_total, 1),
                         "seconds_per_sweep": dt / max(st.reductions, 1),
                         "combinations": combinations_count(n, q), "entries": entries})
            print(rows[-1], flush=True)
    t = Table(title="bnp scaling (generated rigid networks, sigma = 1e-3)")
    cols = ["dim", "n", "pairs", "status", "solutions", "boxes", "empty", "sweeps", "seconds",
            "s/box", "ms/sweep", "combinations", "ms/sweep/n^3"]
    for c in cols:
        t.add_column(c, justify="right")
    for r in rows:
        if r["status"] == "skipped":
            t.add_row(str(r["dim"]), str(r["n"]), "", "skipped (size)", *[""] * 7,
                      str(r["combinations"]), "")
            continue
        ms = 1e3 * r["seconds_per_sweep"]
        t.add_row(str(r["dim"]), str(r["n"]), str(r["pairs"]), r["status"], str(r["solutions"]),
                  str(r["boxes"]), str(r["empty"]), str(r["sweeps"]), f"{r['seconds']:.2f}",
                  f"{r['seconds_per_box']:.3f}", f"{ms:.2f}", str(r["combinations"]),
                  f"{ms / r['n'] ** 3 * 1e3:.3f}e-3")
    Console().print(t)
    args.json.write_text(json.dumps({"rows": rows}, indent=2) + "\n")
    print(f"written: {args.json}")


if __name__ == "__main__":
    main()
