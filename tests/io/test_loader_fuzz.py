"""Fuzz the problem loader with random YAML documents: it returns a Problem or raises one of
locsolve's own errors (a LocsolveError, one line), never anything else."""

from __future__ import annotations

import math
from collections import Counter

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from conftest import PROBLEMS
from locsolve.errors import LocsolveError
from locsolve.io import loads_problem
from locsolve.problem import Problem

TOP_KEYS = ["locsolve", "name", "description", "dimension", "points", "unknown_max",
            "distances", "squared_matrix", "orientations", "directions", "bearings", "anchors",
            "truth", "solver", "expect"]
INNER_KEYS = ["pair", "squared", "range", "value", "tolerance", "error", "face", "apexes", "sign",
              "angle", "azimuth", "elevation", "unit", "sigma", "lower", "upper", "max_boxes",
              "time_limit", "projection", "orientation", "seed", "status", "solutions",
              "max_empty_boxes", "truth_in_solution", "rmse", "methods"]
GOOD_LABELS = st.sampled_from(["A", "B", "C", "D"])
LABELS = st.one_of(GOOD_LABELS, GOOD_LABELS, GOOD_LABELS,
                   st.sampled_from(["P1", 1, 2, 0, -1, "", "a b", True, None, 1.5]))
WORDS = st.sampled_from(["A", "B", "C", "opposite", "same", "free", "deg", "rad", "grad", "3%",
                         "0%", "100%", "-2%", "x%", "1e400", "nan", ".inf", "-.inf", "monotone",
                         "interval", "complete", "incomplete", "mds", "cdm", "bnp", "yes", "~",
                         "1e-3", "0x10", "12:30", "2016-07-01", "*", "&a", "!!str", ""])
NUMBERS = st.one_of(
    st.integers(-5, 5), st.integers(-(10**400), 10**400),
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(-1e3, 1e3), st.floats(1e150, 1e308), st.floats(0, 1e-300),
)
SCALARS = st.one_of(st.none(), st.booleans(), NUMBERS, WORDS, st.text(max_size=6), LABELS)
KEYS = st.one_of(st.sampled_from(TOP_KEYS + INNER_KEYS), st.text(max_size=5), st.integers(-2, 2),
                 st.booleans(), st.none())
VALUES = st.recursive(SCALARS, lambda inner: st.one_of(
    st.lists(inner, max_size=4), st.dictionaries(KEYS, inner, max_size=4)), max_leaves=12)


def maybe(strategy, odds: int = 8):
    """The well-formed shape, but one time in ``odds`` any value at all."""
    return st.integers(0, odds - 1).flatmap(lambda i: VALUES if i == odds - 1 else strategy)


#: a distance: usually a plain number, sometimes any value (NaN, huge, text, a list, ...)
LENGTH = maybe(st.one_of(st.integers(1, 5), st.floats(0.5, 10), st.floats(0, 10)), 12)


def ordered(pair):
    """[lo, hi] sorted when both are plain numbers (usually a valid range), else as drawn."""
    if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in pair):
        return sorted(pair)
    return pair
FORMS = [("squared",), ("range",), ("value",), ("value", "tolerance"), ("value", "error"),
         (), ("squared", "value"), ("range", "tolerance")]


@st.composite
def sections(draw):
    """A document shaped like a problem file over its own points (values still random)."""
    q = draw(st.integers(1, 3))
    labels = draw(st.lists(GOOD_LABELS, min_size=2, max_size=4, unique=True))
    if draw(st.integers(0, 3)) < 3:  # mostly enough points for a face and two apexes
        labels = (labels + [x for x in "ABCDE" if x not in labels])[:max(len(labels), q + 2)]
    label = maybe(st.sampled_from(labels), 10)
    hashable_label = st.one_of(st.sampled_from(labels), st.sampled_from(labels), LABELS)
    good_pair = st.lists(st.sampled_from(labels), min_size=2, max_size=2, unique=True)
    pair = st.integers(0, 5).flatmap(lambda i: good_pair if i < 4 else (
        st.lists(label, max_size=3) if i == 4 else VALUES))
    doc = {"locsolve": draw(maybe(st.just(1), 16)), "dimension": draw(maybe(st.just(q), 16)),
           "points": draw(maybe(st.just(labels), 16))}
    if draw(st.booleans()):
        doc["unknown_max"] = draw(maybe(LENGTH))
    if draw(st.integers(0, 5)) < 5:
        entries = []
        for _ in range(draw(st.integers(1, 4))):
            entry = {"pair": draw(pair)}
            for key in FORMS[draw(st.integers(0, 9)) % len(FORMS) if draw(st.booleans()) else 2]:
                entry[key] = draw(maybe({
                    "squared": st.lists(LENGTH, min_size=2, max_size=2).map(ordered),
                    "range": st.lists(LENGTH, min_size=2, max_size=2).map(ordered),
                    "value": LENGTH, "tolerance": st.floats(0, 1),
                    "error": st.sampled_from(["3%", "50%", "0%", "-1%", 3])}[key]))
            entries.append(entry)
        doc["distances"] = entries
    else:
        n = len(labels)
        cell = st.one_of(st.none(), LENGTH)
        matrix = st.lists(st.lists(cell, min_size=n, max_size=n), min_size=n, max_size=n)
        doc["squared_matrix"] = draw(maybe(st.fixed_dictionaries({"lower": matrix, "upper": matrix})))
    if draw(st.booleans()):
        picked = st.permutations(labels).map(lambda ps: (list(ps[:q]), list(ps[q:q + 2])))
        doc["orientations"] = draw(st.lists(maybe(st.tuples(picked, st.sampled_from(
            [-1, 0, 1, "same", "opposite", "free", 2])).map(lambda fas: {
                "face": fas[0][0], "apexes": fas[0][1], "sign": fas[1]})), min_size=1, max_size=2))
    if draw(st.booleans()):
        angles = {"angle": maybe(st.floats(-4, 4))} if q == 2 else {
            "azimuth": maybe(st.floats(-4, 4)), "elevation": maybe(st.floats(-2, 2))}
        key = draw(st.sampled_from(["directions", "bearings"]))
        doc[key] = draw(st.lists(maybe(st.fixed_dictionaries({"pair": pair, **angles}, optional={
            "unit": maybe(st.sampled_from(["deg", "rad", "grad"])), "sigma": maybe(LENGTH)})),
            min_size=1, max_size=2))
    for key in ("anchors", "truth"):
        if draw(st.booleans()):
            doc[key] = draw(maybe(st.dictionaries(hashable_label, maybe(st.lists(
                st.floats(-10, 10), min_size=q, max_size=q)), max_size=3)))
    for key in ("solver", "expect"):
        if draw(st.integers(0, 3)) == 0:
            doc[key] = draw(maybe(st.dictionaries(st.sampled_from(INNER_KEYS + ["other"]),
                                                  VALUES, max_size=2)))
    if draw(st.integers(0, 7)) == 7:
        doc[draw(KEYS)] = draw(VALUES)  # a key the format may not know
    if draw(st.integers(0, 11)) == 11:
        doc.pop(draw(st.sampled_from(["locsolve", "dimension", "points"])))
    if draw(st.integers(0, 7)) == 7:
        doc["name"] = draw(st.one_of(WORDS, VALUES))
    return doc


DOCUMENT = sections()
EXTRA = st.dictionaries(KEYS, VALUES, max_size=2)


def _load(text: str):
    try:
        return loads_problem(text, "fuzz.yaml")
    except LocsolveError as err:
        line = str(err)
        assert "\n" not in line and line.startswith("fuzz.yaml"), line
        return err


def test_random_documents_load_or_raise_locsolve_errors():
    """600 seeded documents; besides the property, the strategy must not be trivial: it
    yields valid problems (with distances and signs) and many kinds of error."""
    seen: Counter = Counter()

    @settings(derandomize=True, max_examples=600, deadline=None, database=None,
              suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
    @given(DOCUMENT, EXTRA, st.booleans(), st.booleans())
    def check(doc, extra, add_extra, flow):
        if add_extra:
            doc = {**extra, **doc}
        text = yaml.safe_dump(doc, default_flow_style=flow, allow_unicode=True, sort_keys=False)
        out = _load(text)
        assert isinstance(out, (Problem, LocsolveError))
        seen[type(out).__name__] += 1
        if isinstance(out, Problem):
            # a returned problem holds finite, ordered, symmetric squared bounds
            assert out.lower.shape == (out.n, out.n)
            assert all(math.isfinite(v) for v in out.upper.flat)
            assert (out.lower <= out.upper).all() and (out.lower == out.lower.T).all()
            if out.measured_pairs() and out.orientations:
                seen["problem with distances and signs"] += 1

    check()
    assert seen["Problem"] >= 30 and seen["problem with distances and signs"] >= 1, seen
    errors = [name for name in seen if name.endswith("Error")]
    assert len(errors) >= 8, seen


TOKENS = st.sampled_from(["locsolve: 1\n", "dimension: 2\n", "points: [A, B, C]\n", "distances:\n",
                          "  - {pair: [A, B], value: 1}\n", "  - {pair: [A, C], squared: [1, 2]}\n",
                          "orientations:\n", "  - {face: [A, B], apexes: [C, A], sign: same}\n",
                          "truth: {A: [0, 0]}\n", "expect: {solutions: 2}\n", "solver:\n",
                          "  tolerance: -1\n", "- ", ": ", "{", "}", "[", "]", ",", "&x ", "*x",
                          "!!binary ", "? ", "|\n", ">\n", "'", '"', "\t", "  ", "\n", "#", "%YAML 1.2\n",
                          "---\n", "...\n", "<<: *x\n", "\x00", "\ufeff", "\u2028", "1e999", "-0"])


@settings(derandomize=True, max_examples=300, deadline=None)
@given(st.lists(TOKENS, max_size=25))
def test_token_soup_loads_or_raises_locsolve_errors(tokens):
    out = _load("".join(tokens))
    assert isinstance(out, (Problem, LocsolveError))


def test_libyaml_and_pure_python_composers_read_every_document_alike(monkeypatch):
    """The loader composes with libyaml where PyYAML has it and falls back to the pure-Python
    composer for messages; both must read the same problem or raise the same line.  Seeded
    random documents (text tokens, so malformed YAML too) and every file of problems/."""

    import locsolve.io.problem_file as problem_file
    from locsolve.io import problems_equal

    if problem_file._FAST_LOADER is None:  # PyYAML without libyaml: one composer, nothing to compare
        assert not hasattr(yaml, "CSafeLoader")
        return
    fast_loader = problem_file._FAST_LOADER

    def both(text: str):
        # libyaml for every size here (a real file takes it from 64 KiB on)
        monkeypatch.setattr(problem_file, "_FAST_MIN_CHARS", 0)
        fast = _load(text)
        monkeypatch.setattr(problem_file, "_FAST_LOADER", None)
        pure = _load(text)
        monkeypatch.setattr(problem_file, "_FAST_LOADER", fast_loader)
        if isinstance(fast, Problem) or isinstance(pure, Problem):
            assert isinstance(fast, Problem) and isinstance(pure, Problem), (fast, pure)
            assert problems_equal(fast, pure)
        else:
            assert str(fast) == str(pure)
        return fast

    seen: Counter = Counter()

    @settings(derandomize=True, max_examples=300, deadline=None, database=None,
              suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
    @given(DOCUMENT, st.booleans(), st.lists(TOKENS, max_size=8))
    def check(doc, flow, tokens):
        text = yaml.safe_dump(doc, default_flow_style=flow, allow_unicode=True, sort_keys=False)
        seen[type(both(text)).__name__] += 1
        seen[type(both("".join(tokens))).__name__] += 1

    check()
    assert seen["Problem"] >= 10 and len(seen) >= 6, seen
    files = sorted(PROBLEMS.glob("*.yaml"))
    assert files
    for path in files:
        assert isinstance(both(path.read_text(encoding="utf-8")), Problem), path
    # where libyaml is laxer (tabs) or cannot encode the text (a lone surrogate), the
    # pure-Python composer decides, so the answer is the same line
    good = "locsolve: 1\ndimension: 2\npoints: [A, B, C]\n"
    for text in (good.replace("dimension: 2", "dimension:\t2"), good + "name: x\t\n",
                 good.replace("[A, B, C]", "[A,\tB, C]"), good + "name: \ud800\n"):
        out = both(text)
        assert isinstance(out, LocsolveError), (text, out)


@pytest.mark.parametrize("text", ["locsolve: 1\ndimension: 2\npoints: [A, B]\ndescription: >#\n  x\n",
                                  "locsolve: 1\ndimension: 2\npoints: [A,\tB]\n"])
def test_what_libyaml_would_let_through_is_refused_as_the_pure_composer_does(text):
    """libyaml composes every file now (small ones too: a batch's snapshots); where it is laxer
    than the pure-Python composer (a block scalar's header followed by ``#``, a tab) the file
    still gets the pure composer's error."""
    out = _load(text)
    assert isinstance(out, LocsolveError) and "YAML syntax error" in str(out), out
