#!/usr/bin/env python
"""Every answer of a set of solves, bit for bit: the guard of a change meant to leave them as
they are (a compiled kernel, a leaner step).

    python scripts/answers.py --save before.json        # at the old revision
    python scripts/answers.py --check before.json       # at the new one: the differences

Solves the corpus (``problems/*.yaml``), the shared framework (``../shared/bench``) and
generated frameworks (2-D and 3-D, 7 points, seeds 0-3) with the default options, and keeps of
each result what :func:`bench_batch.answer` keeps of a snapshot: status, counts, every
solution's box, coordinates, certificate, proof, estimate and radii (floats as ``float.hex``).
Prints one line per problem that differs and which fields; exit status 1 if any.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import sys
import time
from pathlib import Path

from locsolve.bnp import solve
from locsolve.generate import framework
from locsolve.io.problem_file import load_problem

ROOT = Path(__file__).resolve().parent.parent
SHARED = ROOT.parent / "shared" / "bench"


def _bench_batch():
    spec = importlib.util.spec_from_file_location("bench_batch", ROOT / "scripts" / "bench_batch.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def problems(shared: bool):
    """(name, problem) of every case, in a fixed order."""
    for path in sorted((ROOT / "problems").glob("*.yaml")):
        yield path.stem, load_problem(path)
    if shared:
        for path in sorted(SHARED.glob("*.yaml")):
            yield f"shared/{path.stem}", load_problem(path)
    for dim in (2, 3):
        for seed in range(4):
            yield f"framework-{dim}d-7-{seed}", framework(7, dim, seed=seed)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--save", type=Path, help="write the answers (JSON)")
    ap.add_argument("--check", type=Path, help="compare with a --save file")
    ap.add_argument("--no-shared", action="store_true", help="skip ../shared/bench (seconds)")
    args = ap.parse_args()
    answer, differences = (lambda m: (m.answer, m.differences))(_bench_batch())
    got, t0 = {}, time.perf_counter()
    for name, p in problems(not args.no_shared):
        got[name] = answer(solve(p))
    print(f"{len(got)} problems solved in {time.perf_counter() - t0:.1f} s")
    if args.save:
        args.save.write_text(json.dumps(got))
    if args.check:
        want = json.loads(args.check.read_text())
        lines = [f"{name}: not in the reference" for name in got if name not in want]
        lines += [line for name in got if name in want
                  for line in differences([got[name]], [want[name]], name)]
        print("\n".join(lines) if lines else f"the same answers: {len(got)} of {len(got)}")
        return 1 if lines else 0
    return 0


if __name__ == "__main__":
    sys.exit(main())
