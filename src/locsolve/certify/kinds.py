"""The kinds of certificate (``unique``, ``feasible``, ``no``; what each proves is argued in
:mod:`locsolve.certify.certificate`) and the :class:`Certificate` that carries one."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

UNIQUE, FEASIBLE, NO = "unique", "feasible", "no"
#: the values of ``Solution.certified``
KINDS = (UNIQUE, FEASIBLE, NO)


@dataclass
class Certificate:
    kind: str
    #: why nothing (or only "at most one") is proved; "" for unique and feasible
    reason: str = ""
    #: the configuration the certificate is about (problem units), None for ``no``
    coordinates: np.ndarray | None = None
    #: bound on |coordinates - proved configuration| per coordinate (problem length units);
    #: 0 when the coordinates themselves are the witness, NaN for ``no``
    radius: float = math.nan


def no(reason: str) -> Certificate:
    """The certificate ``no``: nothing proved, and why."""
    return Certificate(NO, reason)
