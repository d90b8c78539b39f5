"""Build of the compiled sweep kernel (everything else is in pyproject.toml).

The kernel must compute bitwise what the numpy pipeline computes: no fused multiply-add and no
reassociation (``-ffp-contract=off``, never ``-ffast-math``).  It is optional: where no C
compiler is found, the install goes on and locsolve runs the numpy pipeline
(``locsolve.bounds.kernel``).
"""

import sys

from setuptools import Extension, setup

args = [] if sys.platform == "win32" else ["-ffp-contract=off", "-fno-fast-math", "-fno-math-errno"]

setup(ext_modules=[Extension("locsolve.bounds._sweep", ["src/locsolve/bounds/_sweep.c"],
                             extra_compile_args=args, optional=True)])
