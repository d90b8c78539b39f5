#!/usr/bin/env python
"""bnp on random minimally rigid frameworks: every assembly mode, counted and timed.

    python scripts/bench_frameworks.py [--dims 2,3] [--sizes 6,7,8] [--seeds 40]
                                       [--reference 0] [--time-limit 60] [--json OUT]
                                       [--problems FILE...]

For each dimension, size and seed: ``locsolve.generate.framework`` (points on a grid in the
unit square or cube, a minimally rigid graph grown by Henneberg steps with edge splits, exact
distances) solved with the default options.  Per case: solutions, how many are certified
``unique``, boxes, sweeps, Newton steps, seconds (wall and CPU).  With ``--reference K``
the first K seeds of each size are also counted by the solver-independent multi-start
Levenberg-Marquardt of ``tests/corpus_reference.py`` (every point free, 2000 starts), and the
two counts are compared.  Prints one row per (dimension, size) -- median and largest seconds,
the most solutions, incomplete runs, certified / total -- then the cases with the most
solutions; writes every case as JSON.  ``--problems``: framework files to solve and time as
well (published ones), one row each.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import time
from pathlib import Path

import numpy as np
from rich.console import Console
from rich.table import Table

from locsolve.bnp import solve
from locsolve.generate import framework

ROOT = Path(__file__).resolve().parent.parent


def reference():
    spec = importlib.util.spec_from_file_location("corpus_reference",
                                                  ROOT / "tests" / "corpus_reference.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def case(dim: int, size: int, seed: int, time_limit: float, ref=None) -> dict:
    p = framework(size, dim, seed=seed)
    wall, cpu = time.perf_counter(), time.process_time()
    r = solve(p, time_limit=time_limit)
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    row = dict(dim=dim, size=size, seed=seed, pairs=int(np.triu(p.measured, 1).sum()),
               status=str(r.status), solutions=len(r.solutions),
               unique=sum(s.certified == "unique" for s in r.solutions),
               boxes=r.stats.boxes_total, sweeps=r.stats.reductions, newton=r.stats.newton,
               seconds=round(wall, 4), cpu_seconds=round(cpu, 4))
    if ref is not None:
        t = time.perf_counter()
        found = ref.free_realizations(p, starts=2000, seed=seed)
        row.update(reference=len(found), reference_seconds=round(time.perf_counter() - t, 2))
    return row


def problem_case(path: str, time_limit: float) -> dict:
    """A framework from a problem file, solved and timed as :func:`case` does."""
    from locsolve.io import load_problem

    p = load_problem(path)
    wall, cpu = time.perf_counter(), time.process_time()
    r = solve(p, time_limit=time_limit)
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    return dict(problem=p.name, dim=p.dimension, size=p.n,
                pairs=int(np.triu(p.measured, 1).sum()), status=str(r.status),
                solutions=len(r.solutions),
                unique=sum(s.certified == "unique" for s in r.solutions),
                boxes=r.stats.boxes_total, sweeps=r.stats.reductions, newton=r.stats.newton,
                seconds=round(wall, 4), cpu_seconds=round(cpu, 4))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--dims", default="2,3")
    ap.add_argument("--sizes", default="6,7,8")
    ap.add_argument("--seeds", type=int, default=40)
    ap.add_argument("--reference", type=int, default=0, metavar="K")
    ap.add_argument("--time-limit", type=float, default=60.0)
    ap.add_argument("--json", default="bench-frameworks.json")
    ap.add_argument("--problems", nargs="*", default=[], metavar="FILE")
    a = ap.parse_args()
    ref = reference() if a.reference else None
    rows = []
    for dim in [int(d) for d in a.dims.split(",")]:
        for size in [int(s) for s in a.sizes.split(",")]:
            for seed in range(a.seeds):
                rows.append(case(dim, size, seed, a.time_limit, ref if seed < a.reference else None))
                r = rows[-1]
                print(f"{dim}-D {size} seed {seed}: {r['solutions']} solutions "
                      f"({r['unique']} unique), {r['boxes']} boxes, {r['seconds']:.3f} s"
                      + (f", reference {r['reference']}" if "reference" in r else ""), flush=True)
    table = Table(title="bnp on random minimally rigid frameworks (exact data)")
    for c in ("dim", "size", "cases", "median s", "max s", "max cpu s", "most solutions",
              "certified / total", "incomplete", "reference agrees"):
        table.add_column(c, no_wrap=True)
    for dim in sorted({r["dim"] for r in rows}):
        for size in sorted({r["size"] for r in rows}):
            g = [r for r in rows if r["dim"] == dim and r["size"] == size]
            if not g:
                continue
            refd = [r for r in g if "reference" in r]
            table.add_row(str(dim), str(size), str(len(g)),
                          f"{np.median([r['seconds'] for r in g]):.3f}",
                          f"{max(r['seconds'] for r in g):.3f}",
                          f"{max(r['cpu_seconds'] for r in g):.3f}",
                          str(max(r["solutions"] for r in g)),
                          f"{sum(r['unique'] for r in g)} / {sum(r['solutions'] for r in g)}",
                          str(sum(r["status"] != "complete" for r in g)),
                          f"{sum(r['reference'] == r['solutions'] for r in refd)} / {len(refd)}"
                          if refd else "-")
    console = Console(width=200)
    console.print(table)
    top = sorted(rows, key=lambda r: -r["solutions"])[:8]
    best = Table(title="the cases with the most solutions")
    for c in ("dim", "size", "seed", "pairs", "solutions", "unique", "boxes", "sweeps",
              "newton", "seconds"):
        best.add_column(c, no_wrap=True)
    for r in top:
        best.add_row(*(str(r[c]) for c in ("dim", "size", "seed", "pairs", "solutions",
                                           "unique", "boxes", "sweeps", "newton", "seconds")))
    console.print(best)
    files = [problem_case(f, a.time_limit) for f in a.problems]
    if files:
        published = Table(title="framework files")
        keys = ("problem", "dim", "size", "pairs", "status", "solutions", "unique", "boxes",
                "sweeps", "newton", "seconds", "cpu_seconds")
        for c in keys:
            published.add_column(c, no_wrap=True)
        for r in files:
            published.add_row(*(str(r[c]) for c in keys))
        console.print(published)
    Path(a.json).write_text(json.dumps(rows + files, indent=1) + "\n", encoding="utf-8")
    print(f"written: {a.json}")


if __name__ == "__main__":
    main()
