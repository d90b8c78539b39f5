"""Build of the compiled kernels: the sweep (``bounds/_sweep.c``), the cut vertices of many
graphs at once (``_cuts.c``, for ``flips.hinges``), the sweeps of the uncertainty enclosure
(``_enclose.c``, for ``uncertainty``), the walks of the sampled radius (``_walk.c``, for
``sampling``), the rows and normal equations of small fits (``_lm.c``, for ``levenberg``), the normal equations of ``embed.refine`` (``_embed.c``) and
the choice of a certificate's square system (``certify/_certify.c``, for ``certify.system``);
everything else is in pyproject.toml.

The kernels must compute bitwise what the numpy pipeline computes: no fused multiply-add and no
reassociation (``-ffp-contract=off``, never ``-ffast-math``).  All are optional: where no C
compiler is found, the install goes on and locsolve runs the numpy pipeline
(``locsolve.bounds.kernel``), the Python search (``locsolve.flips.cut_vertices``) and the
numpy enclosure (``locsolve.uncertainty``), the numpy walks (``locsolve.sampling``) and the
numpy fits (``locsolve.levenberg``).
"""

import sys

from setuptools import Extension, setup

args = [] if sys.platform == "win32" else ["-ffp-contract=off", "-fno-fast-math", "-fno-math-errno"]

#: the header of the buffer checks the kernels share (a change to it rebuilds them)
BUFFERS = ["src/locsolve/_buffers.h"]


def kernel(name: str, source: str) -> Extension:
    """A kernel that must be bitwise numpy's: optional, with the floating-point flags."""
    return Extension(name, [source], extra_compile_args=args, depends=BUFFERS, optional=True)


setup(ext_modules=[kernel("locsolve.bounds._sweep", "src/locsolve/bounds/_sweep.c"),
                   Extension("locsolve._cuts", ["src/locsolve/_cuts.c"], optional=True),
                   kernel("locsolve._enclose", "src/locsolve/_enclose.c"),
                   kernel("locsolve._walk", "src/locsolve/_walk.c"),
                   kernel("locsolve._lm", "src/locsolve/_lm.c"),
                   kernel("locsolve._embed", "src/locsolve/_embed.c"),
                   kernel("locsolve.certify._certify", "src/locsolve/certify/_certify.c")])
