"""The limits of a generated scenario, checked before anything is allocated.

:func:`check_request` refuses a network above them (:class:`~locsolve.errors.OptionError`
naming the option): more nodes than the solver takes, a dimension the loader does not read,
too many orientation signs, a diagonal or a distance noise whose squares would overflow.
:mod:`locsolve.generate` and :mod:`locsolve.campaign` check their requests against them.
"""

from __future__ import annotations

import math

from locsolve.bnp.limits import MAX_REGION_POINTS
from locsolve.errors import OptionError
from locsolve.io.problem_file import MAX_DIMENSION

#: the most nodes of a network: the most points the solver takes, a network reduced region by
#: region (``bnp/limits.py``; one reduced as a whole takes at most 200)
MAX_NODES = MAX_REGION_POINTS
#: the most orientation signs of a network (about 6 MB of YAML, well below what the loader
#: reads; the solver checks every sign of every box)
MAX_ORIENTATIONS = 100_000
#: the largest diagonal of the square and distance noise: squared distances stay finite
MAX_SPAN = 1e100


def orientation_choices(nodes: int, dim: int) -> int:
    """(face, apex pair) choices of ``nodes`` points in ``dim`` dimensions."""
    if nodes < dim + 2:
        return 0
    return math.comb(nodes, dim) * math.comb(nodes - dim, 2)


def check_request(nodes: int, dim: int, *, square: float = 1.0, orient_fraction: float = 0.0,
                  noise_distance: float = 0.0) -> None:
    """Refuse a network above the stated limits, before anything is allocated: more than
    :data:`MAX_NODES` nodes (the solver's own limit), a dimension the loader does not read
    (``MAX_DIMENSION``), more than :data:`MAX_ORIENTATIONS` signs, a diagonal or a distance
    noise above :data:`MAX_SPAN` (squares would overflow).  Raises :class:`OptionError`
    naming the option."""
    if nodes > MAX_NODES:
        raise OptionError(f"{nodes:,} nodes: at most {MAX_NODES}, the most points the solver "
                          "takes (locsolve.bnp.limits.MAX_REGION_POINTS)", option="nodes")
    if dim > MAX_DIMENSION:
        raise OptionError(f"dimension {dim:,}: at most {MAX_DIMENSION}, the most a problem file "
                          "may have", option="dim")
    count = round(orient_fraction * orientation_choices(nodes, dim))
    if count > MAX_ORIENTATIONS:
        raise OptionError(f"{orient_fraction:g} of the {orientation_choices(nodes, dim):,} "
                          f"(face, apex pair) choices of {nodes} points in {dim}-D is "
                          f"{count:,} signs: at most {MAX_ORIENTATIONS:,}", option="orient_fraction")
    for value, flag in ((square, "square"), (noise_distance, "noise_distance"),
                        (orient_fraction, "orient_fraction")):
        if not math.isfinite(value):  # before the limits: "nan: above 1e+100" misleads
            raise OptionError(f"must be a finite number, got {value}", option=flag)
    if not square * math.sqrt(dim) <= MAX_SPAN:
        raise OptionError(f"{square:g}: the diagonal of the {dim}-D box is above {MAX_SPAN:g} "
                          "(squared distances would overflow)", option="square")
    if not noise_distance <= MAX_SPAN:
        raise OptionError(f"{noise_distance:g}: above {MAX_SPAN:g} (squared distances would "
                          "overflow)", option="noise_distance")

