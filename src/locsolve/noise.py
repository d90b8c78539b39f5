"""Noisy reads of true distances and the ranges drawn around them, for generated scenarios.

Distance noise (:func:`noisy_reads`).  By default (``noise="truncated"``) the Gaussian noise
is *truncated* to +-3 sigma by resampling: a draw beyond 3 sigma is replaced by a fresh
Gaussian draw until it is within, so the noise follows the Gaussian conditioned on
``|e| <= 3 sigma`` (a truncated normal, standard deviation 0.987 sigma).  Resampling rather than
clipping: clipping would put 0.27 % of the reads exactly 3 sigma off, the truth on the very
edge of their ranges, an atom no sensor model has.  So the truth meets every range a generated
file writes.  ``noise="untruncated"`` keeps the plain Gaussian (about 0.27 % of the ranges then
miss the truth) and the file's description says so.  Each range's standard deviation is
recorded in ``Problem.sigma`` (``distances[].sigma`` in the file) with ``sigma_factor`` 3.

Outliers (:func:`misread`).  ``outliers`` (a fraction of the measured ranges; at least one when
it is above 0) are misread by a heavy-tailed error: a Laplace error of scale ``outlier_scale``
conditioned on leaving the +-3 sigma range, which by the memorylessness of the exponential is
``+-(3 sigma + Exponential(outlier_scale))`` with a random sign; the read must lie in ``[0,
span]`` (a distance is never read negative nor longer than the scenario's diagonal: such a
draw is redrawn).  A misread range is written as ``+- 3 sigma`` around the misread value, with
the range's own sigma, as any other (the sensor does not know), so the truth leaves every
misread range; the description names the misread pairs (``misread ranges (...): A-B, C-D``,
read back by :func:`misread_pairs`).

:func:`_measure` draws both for the pairs of a scenario and writes their squared ranges
``read +- 3 sigma``, rounded outward and stretched to the truth where it is inside
(:func:`_contain`); :mod:`locsolve.generate` (networks, redraws) and :mod:`locsolve.campaign`
use it.
"""

from __future__ import annotations

import re

import numpy as np

from locsolve.errors import OptionError
from locsolve.problem import Problem
from locsolve.scenario_limits import MAX_SPAN

#: half-width of a range in standard deviations
RANGE_SIGMAS = 3.0


def _squared(x: np.ndarray, i: np.ndarray, k: np.ndarray) -> np.ndarray:
    """Squared distances of pairs (i, k) of the rows of ``x``, as ``locsolve info`` computes
    them (differences, squares, sum over the coordinates)."""
    out = np.empty(len(i))
    step = max(1, (1 << 21) // max(1, x.shape[1]))  # pairs at a time: about 16 MB of differences
    for a in range(0, len(i), step):
        out[a:a + step] = ((x[i[a:a + step]] - x[k[a:a + step]]) ** 2).sum(axis=1)
    return out


def _contain(low: np.ndarray, high: np.ndarray, s: np.ndarray, inside: np.ndarray):
    """Ranges [low, high] rounded outward by one ulp; where ``inside``, also stretched to ``s``."""
    low = np.where(inside, np.minimum(low, s), low)
    high = np.where(inside, np.maximum(high, s), high)
    return np.maximum(np.nextafter(low, -np.inf), 0.0), np.nextafter(high, np.inf)


#: the distance noise: the Gaussian truncated to +-RANGE_SIGMAS by resampling (the default),
#: or the plain Gaussian (see the module docstring)
NOISE_MODELS = ("truncated", "untruncated")
#: default scale of the outliers' error: this fraction of the square's side
#: (:func:`locsolve.generate.network`) or of the room's longest side
#: (:func:`locsolve.campaign.campaign`)
OUTLIER_SCALE = 0.1
#: draws of a misread value in [0, span] before it is clipped there (only when 3 sigma leaves
#: no room on either side, e.g. a sigma as large as the scenario)
MISREAD_TRIES = 100


def check_noise(noise: str, outliers: float = 0.0, outlier_scale: float | None = None) -> None:
    """Refuse a noise model other than :data:`NOISE_MODELS`, an outlier fraction outside
    [0, 1] or a scale not in (0, :data:`MAX_SPAN`] (:class:`OptionError` naming the option)."""
    if noise not in NOISE_MODELS:
        raise OptionError(f"{noise!r}: the noise is {' or '.join(NOISE_MODELS)}", option="noise")
    if not 0.0 <= outliers <= 1.0:
        raise OptionError(f"{outliers:g}: a fraction of the ranges, in [0, 1]", option="outliers")
    if outlier_scale is not None and not 0.0 < outlier_scale <= MAX_SPAN:
        raise OptionError(f"{outlier_scale:g}: must be above 0 and at most {MAX_SPAN:g}",
                          option="outlier_scale")


def noisy_reads(d: np.ndarray, sd, rng: np.random.Generator, *, noise: str = "truncated",
                nonnegative: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Reads ``d + e`` of the true distances ``d`` and their errors ``e``: e ~ N(0, sd^2)
    (``sd`` a scalar or one per distance), redrawn where ``|e| > 3 sd`` (``noise="truncated"``)
    and, with ``nonnegative``, where the read would be negative: the Gaussian conditioned on
    both (a redraw never clips).  The first ``len(d)`` normals are drawn at once, so a draw
    that needs no redraw consumes the generator as the plain Gaussian does."""
    d = np.asarray(d, dtype=np.float64)
    sd = np.broadcast_to(np.asarray(sd, dtype=np.float64), d.shape)
    half = RANGE_SIGMAS * sd
    e = sd * rng.standard_normal(len(d))

    def bad(idx: np.ndarray) -> np.ndarray:
        out = np.zeros(len(idx), dtype=bool)
        if noise == "truncated":
            out |= np.abs(e[idx]) > half[idx]
        if nonnegative:
            out |= d[idx] + e[idx] < 0
        return idx[out]

    pending = bad(np.arange(len(d)))
    while len(pending):  # each redraw is accepted with probability above 0.49
        e[pending] = sd[pending] * rng.standard_normal(len(pending))
        pending = bad(pending)
    return d + e, e


def misread_count(fraction: float, ranges: int) -> int:
    """How many of ``ranges`` a fraction ``fraction`` misreads: ``round(fraction * ranges)``,
    at least one when the fraction is above 0."""
    if fraction <= 0 or ranges == 0:
        return 0
    return min(ranges, max(1, round(fraction * ranges)))


def misread(d: np.ndarray, sd: np.ndarray, rng: np.random.Generator, count: int, scale: float,
            span: float) -> tuple[np.ndarray, np.ndarray]:
    """``count`` distinct random indices of ``d`` (sorted) and their misread values: the true
    distance plus ``+-(3 sd + Exponential(scale))`` (a Laplace error of scale ``scale``
    conditioned on leaving the +-3 sd range), redrawn until the read is in ``[0, span]``; after
    :data:`MISREAD_TRIES` draws (no room beyond 3 sd inside [0, span]) clipped there."""
    d = np.asarray(d, dtype=np.float64)
    sd = np.broadcast_to(np.asarray(sd, dtype=np.float64), d.shape)
    idx = np.sort(rng.choice(len(d), size=count, replace=False))
    reads = np.empty(count)
    pending = np.arange(count)
    for _ in range(MISREAD_TRIES):
        j = idx[pending]
        size = RANGE_SIGMAS * sd[j] + rng.exponential(scale, len(j))
        value = d[j] + size * rng.choice((-1.0, 1.0), len(j))
        ok = (value >= 0) & (value <= span)
        reads[pending[ok]] = value[ok]
        pending = pending[~ok]
        if not len(pending):
            break
    else:
        reads[pending] = np.clip(value[~ok], 0.0, span)
    return idx, reads


def _measure(true_s: np.ndarray, sd: np.ndarray, rng: np.random.Generator, *, noise: str,
             nonnegative: bool, outliers: float, outlier_scale: float | None, span: float):
    """Reads of the pairs whose true squared distances are ``true_s`` (standard deviations
    ``sd``), their squared ranges ``read +- 3 sd`` (:func:`_contain`) and the indices of the
    misread ones.  Exact pairs (sd 0) get the truth's squared distance."""
    true_d = np.sqrt(true_s)
    reads, error = noisy_reads(true_d, sd, rng, noise=noise, nonnegative=nonnegative)
    count = misread_count(outliers, len(true_s))
    bad = np.zeros(0, dtype=np.intp)
    if count:
        if outlier_scale is None:
            raise ValueError("outliers need an outlier scale")
        bad, values = misread(true_d, sd, rng, count, outlier_scale, span)
        reads[bad] = values
        error[bad] = values - true_d[bad]
    half = RANGE_SIGMAS * sd
    inside = np.abs(error) <= half
    low, high = _contain(np.maximum(reads - half, 0.0) ** 2, np.maximum(reads + half, 0.0) ** 2,
                         true_s, inside)
    exact = (sd == 0) & inside  # zero-width ranges: the truth's squared distances
    low[exact] = high[exact] = true_s[exact]
    return reads, low, high, bad



def noise_text(noise: str) -> str:
    """How a description names the noise model."""
    return ("Gaussian truncated at 3 sigma" if noise == "truncated"
            else "untruncated Gaussian: the truth may leave a range")


def misread_text(names: list[str], scale: float) -> str:
    """The description's last part: which ranges were misread (:func:`misread_pairs`)."""
    count = f"{len(names)} range{'s' if len(names) != 1 else ''}"
    return (f"{count} misread by Laplace outliers of scale {scale:g} beyond 3 sigma: "
            + ", ".join(names))


def misread_pairs(problem: Problem | str) -> list[tuple[str, ...]]:
    """The misread pairs a generated problem's description names (labels; [] for none)."""
    text = problem if isinstance(problem, str) else problem.description
    m = re.search(r"misread by Laplace outliers of scale [^:]*: (.*)$", text)
    if not m:
        return []
    return [tuple(pair.split("-", 1)) for pair in m.group(1).split(", ")]
