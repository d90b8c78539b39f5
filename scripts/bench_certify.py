#!/usr/bin/env python
"""What certification proves and what it costs: the corpus and generated planar networks.

    python scripts/bench_certify.py [--nodes 10,15,20,25,30] [--seeds 4] [--json bench-certify.json]

For each problem: its solutions' certificates (unique / feasible / no, isolated solutions only
counted as "to certify"), the largest residual of a certified configuration, the solve's
seconds and the seconds spent in certification (the time of every ``certify`` call of the
finisher, local bisections included).  Prints the rows, the totals and the median
certification time per problem; writes the rows as JSON.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from collections import Counter
from pathlib import Path

import locsolve.bnp.finish as finish
from locsolve import generate
from locsolve.bnp import solve
from locsolve.graph import rigidity
from locsolve.io import load_problem

ROOT = Path(__file__).resolve().parent.parent


def timed_certify():
    spent = [0.0]
    inner = finish.certify

    def certify(*args, **kwargs):
        t0 = time.perf_counter()
        try:
            return inner(*args, **kwargs)
        finally:
            spent[0] += time.perf_counter() - t0

    finish.certify = certify
    return spent


def row(problem, spent, **solve_options):
    spent[0] = 0.0
    t0 = time.perf_counter()
    r = solve(problem, **solve_options)
    seconds = time.perf_counter() - t0
    kinds = Counter(s.certified for s in r.solutions)
    isolated = 0 if r.looks_continuous else len(r.solutions)
    certified = [s for s in r.solutions if s.certified != "no"]
    return {
        "problem": problem.name, "status": str(r.status), "solutions": len(r.solutions),
        "isolated": isolated, "unique": kinds["unique"], "feasible": kinds["feasible"],
        "no": kinds["no"],
        "reasons": sorted({s.certified_reason.split(":")[0] for s in r.solutions
                           if s.certified == "no"}),
        "largest_certified_residual": max((s.residual for s in certified), default=None),
        "seconds": seconds, "certify_seconds": spent[0],
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--nodes", default="10,15,20,25,30")
    ap.add_argument("--seeds", type=int, default=4)
    ap.add_argument("--json", type=Path, default=Path("bench-certify.json"))
    args = ap.parse_args()
    spent = timed_certify()
    groups = {"corpus": [], "networks": []}
    for f in sorted((ROOT / "problems").glob("*.yaml")):
        groups["corpus"].append(row(load_problem(f), spent, time_limit=60))
    for n in (int(x) for x in args.nodes.split(",")):
        for seed in range(args.seeds):
            for noise in (0.01, 0.002):
                p = generate.network(n, 2, radius=0.6 if n < 15 else 0.45,
                                     noise_distance=noise, seed=seed)
                if not rigidity(p.measured, 2).rigid:
                    continue
                p.name = f"{p.name}-noise{noise:g}"
                groups["networks"].append(row(p, spent, time_limit=60, max_boxes=20000))
    for name, rows in groups.items():
        print(f"== {name}")
        for r in rows:
            print(f"{r['problem']:34s} {r['status']:10s} sol {r['solutions']:3d} "
                  f"isolated {r['isolated']:3d} unique {r['unique']:3d} feasible "
                  f"{r['feasible']:3d} no {r['no']:3d}  solve {r['seconds']:7.2f} s  "
                  f"certify {r['certify_seconds']:6.3f} s  {'; '.join(r['reasons'])}")
        iso = sum(r["isolated"] for r in rows)
        ok = sum(r["unique"] + r["feasible"] for r in rows)
        with_sol = [r["certify_seconds"] for r in rows if r["solutions"]]
        print(f"certified {ok} of {iso} isolated solutions; median certification time "
              f"{statistics.median(with_sol) if with_sol else 0:.3f} s per problem with "
              f"solutions (median solve {statistics.median(r['seconds'] for r in rows):.3f} s)")
    args.json.write_text(json.dumps(groups, indent=1), encoding="utf-8")


if __name__ == "__main__":
    main()
