"""Minimal hitting sets of a family of sets (Reiter 1987): every proven infeasible subset of
the measurements (a core) must lose a member, so a repair of ``locsolve diagnose`` is a hitting
set of the cores (:mod:`locsolve.diagnose`)."""

from __future__ import annotations

from collections.abc import Callable


def hitting_sets(cores: list[frozenset[int]], size: int,
                 skip: Callable[[frozenset[int]], bool] = lambda h: False) -> list[frozenset[int]]:
    """The minimal hitting sets of ``cores`` with exactly ``size`` members (Reiter's tree:
    branch on the members of the first core not yet hit), those for which ``skip`` is true
    left out; most frequent members first."""
    freq: dict[int, int] = {}
    for c in cores:
        for j in c:
            freq[j] = freq.get(j, 0) + 1
    out: set[frozenset[int]] = set()
    seen: set[frozenset[int]] = set()

    def hits(h):
        return all(c & h for c in cores)

    def walk(h: frozenset[int]) -> None:
        if h in seen:
            return
        seen.add(h)
        unhit = next((c for c in cores if not c & h), None)
        if unhit is None:
            if len(h) == size and all(not hits(h - {j}) for j in h) and not skip(h):
                out.add(h)
            return
        if len(h) < size:
            for j in unhit:
                walk(h | {j})

    walk(frozenset())
    return sorted(out, key=lambda h: (-sum(freq[j] for j in h), sorted(h)))
