"""One BLAS thread for the command line, unless the user chose (imports no numpy).

locsolve's linear algebra is small (a few hundred unknowns), where BLAS threads gain little,
and on a busy machine their spin-waiting cost seconds (2-D, 100 points: 11 least-squares steps
took 3.6 s with OpenBLAS threads, 0.09 s without).  The variables only act when set before
numpy is imported, and they hold for the whole process and its children.
"""

from __future__ import annotations

import os

VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def single_blas_thread() -> None:
    """Set every variable of :data:`VARIABLES` to 1 when none of them is set (a user's own
    choice of any of them stands, and then the others are left alone too)."""
    if not any(v in os.environ for v in VARIABLES):
        for v in VARIABLES:
            os.environ[v] = "1"
