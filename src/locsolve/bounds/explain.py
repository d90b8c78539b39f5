"""Which projection combination emptied a box: an infeasibility reason, as data and words.

Run once, on the box a sweep emptied: the first-level axes (and in 3-D the second-level ones)
are tried one at a time until one alone empties the box, and on its line the triangle of
Algorithm 1 (Porta et al. 2016, Sec. 4.2) whose two candidates both miss the range is named.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from locsolve.bounds.line import reduce_line
from locsolve.bounds.projection import axis_ends, others_of, project
from locsolve.numerics import SLACK


def _signs(plan, leaves):
    if not plan.signs:
        return None
    return {j: (mm[leaves], mp[leaves]) for j, (mm, mp) in plan.signs.items()}


def _group(members) -> tuple[int, ...]:
    return tuple(int(i) for i in np.flatnonzero(members))


#: the points a projection merged into one point of its line or plane ("A=B"), ascending;
#: most groups are a single point
Group = tuple[int, ...]

#: the words for what emptied a box other than a projection (``Reason.by``)
_FIXED = {
    "angles": "the angles emptied the root box: no configuration within the ranges meets them "
              "all (locsolve info lists them)",
    "turns": "the signed angles emptied the root box: no configuration within the ranges turns "
             "their triangles as they say (nor all the other way)",
}


@dataclass(frozen=True)
class Reason:
    """Why a box is empty, as data; ``str()`` gives the words a result reports (so that
    ``diagnose`` and others read the fields, never the words back).

    ``by`` names what emptied it:

    * ``"projection"``: a sweep.  ``axes``: the projection axes in order, each its two ends
      (empty: no single combination explains it); on the last axis's line ``pair`` (I, K) is the
      pair whose range fits neither candidate of Algorithm 1 through ``pivot`` J, or only
      ``signed`` the one its orientation sign allows (no ``pair``: the line alone is empty);
    * ``"smoothing"``: bound smoothing during reduction emptied ``pair`` through ``pivot``;
    * ``"angles"``, ``"turns"``: the angle or signed-angle contractor (no points).

    ``root``: the words say it was the root box the projections emptied.  ``labels``: the
    points' names the words use.
    """

    labels: tuple[str, ...]
    by: str = "projection"
    axes: tuple[tuple[Group, Group], ...] = ()
    pair: tuple[Group, Group] | None = None
    pivot: Group | None = None
    signed: bool = False
    root: bool = False

    @property
    def points(self) -> tuple[int, ...]:
        """Every point the words name (indices), ascending."""
        groups = [g for axis in self.axes for g in axis] + list(self.pair or ())
        if self.pivot is not None:
            groups.append(self.pivot)
        return tuple(sorted({i for g in groups for i in g}))

    @property
    def text(self) -> str:
        return str(self)

    def _name(self, group: Group) -> str:
        return "=".join(self.labels[i] for i in group)

    def __str__(self) -> str:
        if self.by in _FIXED:
            return _FIXED[self.by]
        if self.by == "smoothing":
            assert self.pair is not None and self.pivot is not None  # what it emptied, through
            I, K = (self._name(g) for g in self.pair)
            return f"the range of {I}-{K} emptied through {self._name(self.pivot)} during reduction"
        words = self._projection()
        if not self.root:
            return words
        return "projection range reduction emptied the root box" + (f": {words}" if words else "")

    def _projection(self) -> str:
        if not self.axes:
            return ""
        along = "projection along " + ", then ".join(
            f"{self._name(a)}-{self._name(b)}" for a, b in self.axes)
        if self.pair is None or self.pivot is None:
            return along + " empties the box"
        I, K = (self._name(g) for g in self.pair)
        J = self._name(self.pivot)
        how = ("the one its orientation sign allows" if self.signed
               else f"|d({I},{J}) - d({J},{K})| nor d({I},{J}) + d({J},{K})")
        return (f"{along} puts the points on a line where the range of {I}-{K} fits "
                f"{'neither ' if not self.signed else ''}{how} (pivot {J})")


def explain_empty(plan, lower, upper, labels) -> Reason | None:
    """Why one sweep of ``plan`` empties the box ``lower, upper``, in words with the points
    they name; None when no single combination does (the intersection of several did)."""
    n = plan.n
    if plan.levels == 0 or n < 3:
        return None
    a, b = axis_ends(n)  # (each axis's other points as it is tried: no (A, n-2) table)
    A = len(a)
    per = plan.leaves // A
    lo, hi = lower[None], upper[None]
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        for ax in range(A):
            leaves = ax * per + np.arange(per)
            clo, chi, _info = project(lo, hi, mode=plan.mode, sel=np.array([ax]))
            members = np.zeros((n - 1, n), dtype=bool)
            members[0, [a[ax], b[ax]]] = True
            members[np.arange(1, n - 1), others_of(n, a[ax], b[ax])[0]] = True
            path = [((int(a[ax]),), (int(b[ax]),))]
            if plan.levels == 1:
                _, _, e = reduce_line(clo, chi, _signs(plan, leaves))
                if not e[0]:
                    continue
                return _reason(path, _triangle(clo[0], chi[0], _signs(plan, leaves)),
                               members, labels)
            # 3-D: the second-level axis of this child that empties it alone
            m = n - 1
            a2, b2 = axis_ends(m)
            for j in range(len(a2)):
                glo, ghi, _ = project(clo, chi, mode=plan.mode, sel=np.array([j]))
                leaf = leaves[j:j + 1]
                _, _, e = reduce_line(glo, ghi, _signs(plan, leaf))
                if not e[0]:
                    continue
                sub = np.zeros((m - 1, n), dtype=bool)
                sub[0] = members[a2[j]] | members[b2[j]]
                sub[np.arange(1, m - 1)] = members[others_of(m, a2[j], b2[j])[0]]
                path2 = [*path, (_group(members[a2[j]]), _group(members[b2[j]]))]
                return _reason(path2, _triangle(glo[0], ghi[0], _signs(plan, leaf)), sub, labels)
    return None


def _triangle(lo, hi, signs):
    """The first (i, j, k) of a line box whose candidates |d_ij - d_jk| and d_ij + d_jk (those
    the signs allow) both miss the range of d_ik by more than the slack; None if none alone."""
    m = lo.shape[0]
    dl, dh = np.sqrt(np.maximum(lo, 0.0)), np.sqrt(np.maximum(hi, 0.0))
    for j in range(m):
        no_minus = no_plus = None
        if signs and j in signs:
            no_minus, no_plus = signs[j][0][0], signs[j][1][0]
        for i in range(m):
            for k in range(i + 1, m):
                if j in (i, k):
                    continue
                lij, hij, ljk, hjk = dl[i, j], dh[i, j], dl[j, k], dh[j, k]
                minus = (max(lij - hjk, ljk - hij, 0.0), max(hij - ljk, hjk - lij))
                plus = (lij + ljk, hij + hjk)
                fits = []
                if no_minus is None or not no_minus[i, k]:
                    fits.append(minus)
                if no_plus is None or not no_plus[i, k]:
                    fits.append(plus)
                if all(c_lo > dh[i, k] + SLACK or c_hi < dl[i, k] - SLACK for c_lo, c_hi in fits):
                    return i, j, k, len(fits) < 2
    return None


def _reason(path, triangle, members, labels) -> Reason:
    if triangle is None:
        return Reason(tuple(labels), axes=tuple(path))
    i, j, k, signed = triangle
    return Reason(tuple(labels), axes=tuple(path), pair=(_group(members[i]), _group(members[k])),
                  pivot=_group(members[j]), signed=signed)
