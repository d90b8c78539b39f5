"""Which projection combination emptied a box: the words of an infeasibility reason.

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


def _name(members, labels) -> str:
    return "=".join(labels[i] for i in np.flatnonzero(members))


@dataclass(frozen=True)
class Reason:
    """Why a box is empty: the words, and the points (indices) they name, as data (so that
    ``diagnose`` need not read them back out of the words)."""

    text: str
    points: tuple[int, ...] = ()

    def __str__(self) -> str:
        return self.text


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
            path = [f"{labels[a[ax]]}-{labels[b[ax]]}"]
            on_path = {int(a[ax]), int(b[ax])}
            if plan.levels == 1:
                _, _, e = reduce_line(clo, chi, _signs(plan, leaves))
                if not e[0]:
                    continue
                return _words(path, _triangle(clo[0], chi[0], _signs(plan, leaves)),
                              members, labels, on_path)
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
                path2 = path + [f"{_name(members[a2[j]], labels)}-{_name(members[b2[j]], labels)}"]
                on_path2 = on_path | set(np.flatnonzero(members[a2[j]] | members[b2[j]]).tolist())
                return _words(path2, _triangle(glo[0], ghi[0], _signs(plan, leaf)), sub, labels,
                              on_path2)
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


def _words(path, triangle, members, labels, on_path: set[int]) -> Reason:
    along = "projection along " + ", then ".join(path)
    if triangle is None:
        return Reason(along + " empties the box", tuple(sorted(on_path)))
    i, j, k, signed = triangle
    I, J, K = (_name(members[x], labels) for x in (i, j, k))
    how = ("the one its orientation sign allows" if signed
           else f"|d({I},{J}) - d({J},{K})| nor d({I},{J}) + d({J},{K})")
    named = on_path | set(np.flatnonzero(members[i] | members[j] | members[k]).tolist())
    return Reason(f"{along} puts the points on a line where the range of {I}-{K} fits "
                  f"{'neither ' if not signed else ''}{how} (pivot {J})", tuple(sorted(named)))
