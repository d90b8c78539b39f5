"""bnp: the branch-and-prune solver (Porta et al. 2016) as a compared method: every solution.

:func:`estimate` calls :func:`locsolve.bnp.solve` and returns the best estimate (else the
coordinates) of every solution it isolates (frame ``solutions``: each set up to a rigid
transform, so the metrics
align each one with a rigid transform with reflection and keep the best-matching one).

Budget: ``max_boxes`` and ``time_limit`` default to :data:`DEFAULTS`, so that one call in
``locsolve compare`` stays bounded; a problem's own ``solver`` section and the caller's
options take precedence, in that order.  Other options (``tolerance``, ``projection``,
``orientation``) are passed through.

``info``: ``status`` (the solver's ``complete``, ``incomplete`` or ``infeasible``),
``boxes`` (boxes processed), ``solutions``, ``stop_reason`` / ``infeasible_reason``,
``tolerance``, ``largest_residual`` (largest violation of an input range by a solution's
coordinates, squared units) and ``certified`` (how many solutions are ``unique``,
``feasible`` and ``no``: certify/certificate.py).  An infeasible problem is an ``ok`` estimate without
coordinates: "no configuration" is the solver's answer, not a breakdown.

Not applicable: a measurement graph that is not generically rigid in the problem's
dimension.  Its solutions form a continuum, which branch and prune can only cover by boxes
until the budget runs out (and merging thousands of solution boxes then takes minutes);
pass ``rigid_only=False`` to run the solver anyway.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from locsolve.bnp import solve
from locsolve.graph import rigidity
from locsolve.methods.base import SOLUTIONS, Estimate
from locsolve.problem import Problem

NAME = "bnp"

#: budget of one call unless the problem's solver section or the caller says otherwise
DEFAULTS: dict[str, Any] = {"max_boxes": 20_000, "time_limit": 60.0}


def options_for(problem: Problem, options: dict[str, Any]) -> dict[str, Any]:
    """Solver options: :data:`DEFAULTS` unless set by ``problem.solver``, then ``options``."""
    solver = problem.solver or {}
    merged = {k: v for k, v in DEFAULTS.items() if solver.get(k) is None}
    merged.update({k: v for k, v in options.items() if v is not None})
    return merged


def estimate(
    problem: Problem,
    *,
    rng: np.random.Generator | None = None,
    rigid_only: bool = True,
    **options: Any,
) -> Estimate:
    """Every solution of ``problem`` found by branch and prune (deterministic; ``rng`` unused).

    ``options``: ``tolerance``, ``max_boxes``, ``time_limit``, ``projection``,
    ``orientation`` as for :func:`locsolve.bnp.solve`.
    """
    if rigid_only:
        from locsolve.angles import all_angles, triples

        # angles are rows of the rigidity matrix too (a flex of the ranges they fix is rigid)
        r = rigidity(problem.measured, problem.dimension, angles=triples(all_angles(problem)))
        from locsolve.bnp.components import wanted
        from locsolve.options import Options

        # a network the solve splits into rigid components is scored component by component
        split = wanted(problem, Options.from_problem(problem, **{
            k: v for k, v in options.items() if k == "components" and v is not None}), r)
        if not r.rigid and not split:
            return Estimate.not_applicable(
                SOLUTIONS,
                f"bnp needs a rigid measurement graph: it is not rigid in {problem.dimension}-D "
                f"({r.flexes} flex{'es' if r.flexes != 1 else ''}), so the solutions form a "
                "continuum rather than isolated configurations",
                rigidity_rank=r.rank,
                required_rank=r.required,
            )
    result = solve(problem, **options_for(problem, options))
    info: dict[str, Any] = {
        "status": result.status,
        "boxes": int(result.stats.boxes_total),
        "solutions": len(result.solutions),
        "solution_boxes": int(result.stats.boxes_solution),
        "tolerance": float(result.tolerance),
        "largest_residual": max((float(s.residual) for s in result.solutions), default=None),
        "looks_continuous": bool(result.looks_continuous),
        "certified": {kind: sum(s.certified == kind for s in result.solutions)
                      for kind in ("unique", "feasible", "no")},
    }
    if result.stop_reason:
        info["stop_reason"] = result.stop_reason
    if result.infeasible_reason:
        info["infeasible_reason"] = result.infeasible_reason
    reason = result.stop_reason or result.infeasible_reason or ""
    # each solution's best estimate (locsolve/estimate.py) where it has one: what the
    # summary presents first; else its feasible configuration
    coordinates = [_shown(s) for s in result.solutions]
    if result.components is not None:  # each solved component's, in its own frame
        info["components"] = [{"points": list(c.points),
                               "coordinates": [_shown(s) for s in c.solutions]}
                              for c in result.components if c.solved and c.solutions]
    return Estimate(coordinates, SOLUTIONS, info, reason=f"{result.status}: {reason}" if reason else "")


def _shown(solution) -> np.ndarray:
    return np.array(solution.coordinates if solution.estimate is None else solution.estimate,
                    dtype=np.float64)
