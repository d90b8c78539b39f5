"""One solve spread over workers, under one global box and time budget.

Below the root, subtrees are independent: the root is bisected (breadth first, here) into a
few open boxes, which are shared out to the executor's workers in rounds.  Each task searches
its boxes within its share of the boxes left; what a task leaves pending comes back and is
shared out again in the next round, until nothing is pending or the budget is spent.  One
:func:`~locsolve.bnp.finish.finish` then makes the result from every record, as for a serial
solve.
"""

from __future__ import annotations

import threading
from contextlib import contextmanager

from locsolve.anchors import fold
from locsolve.bnp import components
from locsolve.bnp.box import Box
from locsolve.bnp.finish import finish
from locsolve.bnp.prepare import prepare
from locsolve.bnp.search import Budget, Carry, SearchRecord, search
from locsolve.executors import StopFlag
from locsolve.options import Options
from locsolve.result import Result


def _search_part(task):
    setup, boxes, max_boxes, stop, retry, carry = task
    return search(setup, boxes, Budget.of(setup, max_boxes, should_stop=stop), retry, carry)


#: seconds between two looks of the watcher at the caller's ``should_stop()``
WATCH_EVERY = 0.05


@contextmanager
def _watching(should_stop):
    """A :class:`~locsolve.executors.StopFlag` that the workers' searches poll, set as soon as
    ``should_stop()`` (a signal, seen in this process) says so: a thread looks every
    :data:`WATCH_EVERY` seconds, since this process may be waiting on the workers."""
    flag = StopFlag()
    done = threading.Event()

    def watch() -> None:
        while not done.wait(WATCH_EVERY):
            stop = should_stop()
            if stop:
                flag.set(stop if isinstance(stop, str) else "interrupted")
                return

    watcher = threading.Thread(target=watch, name="locsolve-stop", daemon=True)
    if should_stop is not None:
        watcher.start()
    try:
        yield flag
    finally:
        done.set()
        if watcher.is_alive():
            watcher.join()
        flag.close()


def split_solve(problem, ex, *, parts: int | None = None, progress=None, should_stop=None,
                **options) -> Result:
    """Solve ``problem`` on executor ``ex``, in about ``parts`` independent subtrees at a time
    (default: 4 per worker).

    ``should_stop()`` (a signal) is watched here and passed on to the workers' searches
    (:func:`_watching`): they stop within one sweep and hand back their boxes, pending, as a
    serial search does; the time limit's deadline is one clock for every process."""
    problem = fold(problem)  # anchors are data (a problem built in code is not folded yet)
    setup = prepare(problem, Options.from_problem(problem, **options))
    if components.applies(problem, setup):  # components are small: solved in this process
        return components.solve_components(problem, setup, progress=progress,
                                           should_stop=should_stop)
    parts = parts or 4 * max(getattr(ex, "workers", 1), 1)
    left = setup.options.max_boxes
    records: list[SearchRecord] = []
    frontier = [] if setup.root is None else [Box(*setup.root)]
    stop_reason = None
    # the Newton widths of the frontier's boxes, from their parents (SearchRecord.retry): each
    # subtree is searched as the serial search would search it
    retry: dict[tuple[int, ...], float] = {}
    # and what else they take from their parents (SearchRecord.carry)
    carry: dict[tuple[int, ...], Carry] = {}

    def take(record: SearchRecord) -> None:
        nonlocal left, stop_reason
        left -= record.stats.boxes_total
        frontier.extend(record.pending)
        retry.update(record.retry)
        carry.update(record.carry)
        if record.stop_reason and not record.stop_reason.startswith("box budget"):
            stop_reason = record.stop_reason  # a time limit, a signal, a full queue: global
        record.pending, record.stop_reason, record.retry, record.carry = [], None, {}, {}
        records.append(record)
        if progress is not None:
            progress(setup.options.max_boxes - left, len(frontier),
                     sum(len(r.solutions) for r in records))

    # breadth first until there are enough open boxes to share out
    while frontier and len(frontier) < parts and left > 0 and stop_reason is None:
        box = frontier.pop(0)
        take(search(setup, [box], Budget.of(setup, 1, should_stop=should_stop),
                    {box.path: retry.pop(box.path)} if box.path in retry else None,
                    {box.path: carry.pop(box.path)} if box.path in carry else None))
    with _watching(should_stop) as flag:

        def tasks(groups, share):
            # stop_reason and frontier are read as they are when each group is handed out
            for g in groups:
                if stop_reason is not None or flag() is not None:
                    frontier.extend(g)  # not started: pending as they are
                else:
                    yield (setup, g, share, flag,
                           {b.path: retry.pop(b.path) for b in g if b.path in retry},
                           {b.path: carry.pop(b.path) for b in g if b.path in carry})

        while frontier and left > 0 and stop_reason is None:
            frontier.sort(key=lambda b: b.path)
            k = min(parts, len(frontier), left)
            groups = [frontier[j::k] for j in range(k)]
            frontier = []
            share = left // k
            handed = tasks(groups, share)
            for _, record in ex.imap(_search_part, handed):
                take(record)
            for _ in handed:  # (what imap did not take is pending, above)
                pass
            if stop_reason is None and (stop := flag()) is not None:
                stop_reason = stop
    if frontier:
        records.append(SearchRecord(pending=frontier, stop_reason=stop_reason or (
            f"box budget reached ({setup.options.max_boxes} boxes)")))
    result = finish(problem, setup, records)
    result.parameters.update(split_parts=parts, executor=getattr(ex, "name", "?"))
    return result
