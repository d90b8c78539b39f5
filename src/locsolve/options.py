"""The solver's options: one definition for the library, the ``solver:`` section of a problem
file and the flags of ``locsolve solve``.

Each field of :class:`Options` carries its kind, its help text and whether it is a CLI flag;
the loader (``io/sections.py``) accepts exactly the fields marked ``file`` and the CLI
(``cli/solve.py``) offers exactly those marked ``cli``, so an accepted key always takes effect.
The search policy (solution criterion, merging, embedding, flex verdict, axes per sweep) is
named here rather than written as literals in the driver.

:data:`RULES` is the one statement of how each option's values are checked (its :class:`Rule`:
the type of value, the bounds or choices, and the message of each way to break them).  The
three layers that take options read their input (a Python value, a YAML node, a flag's text)
and apply the rule; each adds only its location and its error kind: :func:`check` an
:class:`OptionError` naming the parameter, the loader a :class:`~locsolve.errors.ProblemError`
at ``FILE:LINE:COL: solver.name``, the command line an :class:`OptionError` naming the flag.
"""

from __future__ import annotations

import math
from dataclasses import MISSING, dataclass, field, fields, replace
from typing import Any

from locsolve.errors import OptionError

#: what is wrong with a value that breaks its rule: not the type of value the option takes,
#: not finite, or outside its bounds or choices (the loader raises WrongTypeError,
#: NonFiniteError and InvalidValueError for them, the library and the CLI an OptionError)
TYPE, FINITE, RANGE = "type", "finite", "range"


class RuleError(ValueError):
    """A value that breaks its option's :class:`Rule`: :attr:`problem` is TYPE, FINITE or
    RANGE, :attr:`requirement` the message without the value (``must be at least 1``)."""

    def __init__(self, problem: str, requirement: str) -> None:
        super().__init__(requirement)
        self.problem = problem
        self.requirement = requirement

    def got(self, shown: str) -> str:
        """The message with the value as the layer shows it: ``must be at least 1, got 0``."""
        return f"{self.requirement}, got {shown}"


@dataclass(frozen=True)
class Rule:
    """How the values of one option (of one kind, in KIND_RULES) are checked, and what each
    message says.

    ``takes`` is the type of value: ``flag`` (true or false), ``choice`` (one of ``words``),
    ``whole`` (an int of at least ``low``; ``words`` are taken besides a number) or ``number``
    (a finite float above ``low`` and below ``high``).  ``optional``: the library's None (the
    automatic default) is taken too, for options whose default is None.
    """

    kind: str
    takes: str
    low: float = 0
    high: float = math.inf
    words: tuple[str, ...] = ()
    optional: bool = False

    @property
    def expects(self) -> str:
        """What a value must be: the requirement of a TYPE failure."""
        if self.takes == "flag":
            return "true or false"
        if self.takes == "choice":
            return "one of " + ", ".join(self.words)
        what = "a whole number" if self.takes == "whole" else "a number"
        return f"{what}, {' or '.join(self.words)}" if self.words else what

    @property
    def bounds(self) -> str:
        """The range a value of the right type must be in: the requirement of a RANGE failure."""
        if self.takes in ("flag", "choice"):
            return self.expects
        if self.takes == "whole":
            return f"at least {self.low:g}"
        return f"> {self.low:g}" + (f" and < {self.high:g}" if self.high < math.inf else "")

    def broken(self, problem: str) -> RuleError:
        """The error of a value with that ``problem``."""
        return RuleError(problem, "must be " + {TYPE: self.expects, FINITE: "a finite number",
                                                RANGE: self.bounds}[problem])

    def check(self, value: Any) -> Any:
        """``value`` as the option holds it (a whole number as int, a number as float), else
        :class:`RuleError`.  Python values: a bool is not a number, a float is not whole."""
        if self.takes == "flag":
            if not isinstance(value, bool):
                raise self.broken(TYPE)
            return value
        if isinstance(value, str) and value in self.words:
            return value
        if self.takes == "choice":
            raise self.broken(RANGE if isinstance(value, str) else TYPE)
        if isinstance(value, bool) or not isinstance(value, int if self.takes == "whole"
                                                     else (int, float)):
            raise self.broken(TYPE)
        if self.takes == "whole":
            if value < self.low:
                raise self.broken(RANGE)
            return int(value)
        try:
            number = float(value)
        except OverflowError:  # an int too large for a float
            number = math.inf if value > 0 else -math.inf
        if not math.isfinite(number):
            raise self.broken(FINITE)
        if not self.low < number < self.high:
            raise self.broken(RANGE)
        return number


#: the rule of each kind of option (a choice's words are its field's ``choices``)
KIND_RULES = {
    "positive": Rule("positive", "number"),
    "fraction": Rule("fraction", "number", high=1.0),
    "count": Rule("count", "whole", low=1),
    "nonnegative": Rule("nonnegative", "whole", low=0),
    "choice": Rule("choice", "choice"),
    "flag": Rule("flag", "flag"),
    "axes": Rule("axes", "whole", low=1, words=("all", "auto")),
}
#: kinds of option values: what the loader reads, the CLI parses and :func:`check` accepts
KINDS = tuple(KIND_RULES)


def _opt(default, kind: str, help: str, *, cli: bool = False, file: bool = True,
         choices: tuple[str, ...] = ()):
    assert kind in KIND_RULES and (kind == "choice") == bool(choices), kind
    return field(default=default, metadata={"kind": kind, "help": help, "cli": cli,
                                            "file": file, "choices": choices})


@dataclass(frozen=True)
class Options:
    """Options of one solve; every field is documented by its ``help``."""

    tolerance: float | None = _opt(
        None, "positive", "Squared-distance width below which a box is a solution, for every "
        "pair (default: uncertainty_factor x the widest measured range, or exact_relative x "
        "the problem's scale for exact data; with interval data far pairs get wider widths, "
        "see path_factor, which an explicit tolerance switches off).", cli=True)
    max_boxes: int = _opt(100_000, "count", "Box budget of the whole solve.", cli=True)
    time_limit: float | None = _opt(
        None, "positive", "Seconds before the search stops, incomplete (checked between "
        "reduction sweeps).", cli=True)
    max_pending: int = _opt(200_000, "count", "Bound on the queue of pending boxes (memory).",
                            cli=True)
    projection: str = _opt("monotone", "choice", "Range evaluation in projection and "
                           "back-projection: monotone (Porta et al. 2016) or interval (the "
                           "ablation).", cli=True, choices=("monotone", "interval"))
    orientation: bool = _opt(True, "flag", "Use the problem's orientation signs.", cli=True)
    save_tree: bool = _opt(False, "flag", "Also store the search tree in the result.",
                           cli=True)
    axes_per_sweep: int | str = _opt(
        "auto", "axes", "First-level projection axes per sweep: all, a number, or auto (all up "
        "to auto_axes_above points, then auto_axes_factor x n).", cli=True)
    pivots: int | str = _opt(
        "auto", "axes", "Pivots of Algorithm 1 per projection combination: all, a number, or auto "
        "(all up to auto_axes_above points, then auto_pivots).  With a number, each sweep chooses "
        "its axes, their pivots and (3-D) their second-level axes by what they can contribute.",
        cli=True)
    components: str = _opt(
        "auto", "choice", "Solve a network that is not rigid (or not connected) as its rigid "
        "components, each on its own, and report which points they determine: on, off, or "
        "auto (on above auto_axes_above points, and whenever the measured pairs are not "
        "connected: a point measured to nothing, or parts no range ties together).", cli=True,
        choices=("auto", "on", "off"))
    seed: int = _opt(0, "nonnegative", "Seed of the order in which sweeps take the first-level "
                     "axes when axes_per_sweep limits them.", cli=True)
    newton: bool = _opt(True, "flag", "Krawczyk (interval Newton) steps where projection "
                        "converges slowly: the quadratic endgame near isolated solutions.",
                        cli=True)
    local: bool = _opt(
        True, "flag", "The local solution test: with interval data, the default tolerance, no "
        "orientation signs and rigid measured pairs, a box within 2 x local_factor of its "
        "solution widths is one solution box when it holds a configuration meeting its ranges, "
        "each range is within the larger of its width and local_factor times the first-order "
        "width of the solution region there, and no second configuration apart from it is found "
        "(bnp/local.py).", cli=True)
    flip_limit: int = _opt(
        256, "count", "Flip twins enumerated as solution boxes: when the flips of the measured "
        "graph (locsolve/flips.py) multiply to more configurations than this, each flip is "
        "pinned to one side by an orientation sign of its hinge and two points (bounds/pins.py), "
        "the search finds the configurations that keep every pin, and each is reported with "
        "its 2^k flip twins (exact reflections) instead of searching for them.", cli=True)
    certify: bool = _opt(True, "flag", "Prove each solution (certify/certificate.py): unique for exact "
                         "data, feasible (a configuration meeting every range) otherwise.",
                         cli=True)
    # --- the search policy ------------------------------------------------------------------
    newton_slow: float = _opt(
        0.8, "fraction", "A Krawczyk step follows a sweep that shrinks no range by more than "
        "this fraction of its width.")
    newton_width: float = _opt(
        0.1, "positive", "...and when no range of the box is wider than this (internal units, "
        "the largest measured squared distance being 1): wider boxes rarely let it contract.")
    newton_points: int = _opt(
        60, "count", "Krawczyk steps only up to this many points (their linear algebra grows as "
        "the cube of the coordinates).")
    stall: float = _opt(0.05, "fraction", "A box is reduced to its fixpoint when no range "
                        "shrinks by more than this fraction of its width in a sweep.")
    cycle_stall: float = _opt(
        0.01, "fraction", "With a subset of the axes per sweep, a box's reduction also ends "
        "after a full cycle of the axes that shrank its ranges by less than this fraction of "
        "their widths on average.")
    max_sweeps: int = _opt(1000, "count", "Reduction sweeps of one box at most.")
    uncertainty_factor: float = _opt(
        25.0, "positive", "Default tolerance for interval data: this many times the widest "
        "measured range (25 gives the paper's one and eight solution boxes for the robots).")
    path_factor: float = _opt(
        32.0, "positive", "With the default tolerance and interval data, a far pair's (neither "
        "measured nor measured to a common point) solution width is at least this many times "
        "the uncertainty its shortest path of measured ranges implies (2 x its largest "
        "distance x the sum of their widths in distance); the reduction's fixpoint on one "
        "solution's region of a generated network is up to 8 (2-D) and 31 (3-D) times that "
        "bound.  An explicit tolerance applies to every pair.")
    local_factor: float = _opt(
        8.0, "positive", "The local solution test's factor (see local): one solution's box at "
        "the reduction's fixpoint spans up to about 5 first-order widths of its region "
        "(generated 3-D networks), a box that holds a flip of one point 7.4 and more (which "
        "the test's probes for a second configuration refuse: mirror images of points "
        "measured to q points, and the far ends of the widest pairs).")
    exact_relative: float = _opt(
        1e-8, "positive", "Default tolerance for exact data, and its floor: this fraction of "
        "the largest measured squared distance.")
    floor_fraction: float = _opt(
        0.25, "fraction", "Ranges narrower than this fraction of their solution width count "
        "as converged in a reduction (exact data would sweep forever at the rounding floor).")
    merge_slack: float = _opt(
        1.0, "positive", "Solution boxes closer than this many solution widths (pair by "
        "pair) are one solution.")
    member_embeddings: int = _opt(
        32, "count", "Members of a merged solution tried for an embedding that fits the input "
        "ranges when the hull's own embedding does not.")
    certify_boxes: int = _opt(
        16, "count", "Sub-boxes of a local bisection of a solution box tried for a feasible "
        "configuration when its embedding and its members give none.")
    certify_time: float = _opt(
        10.0, "positive", "Seconds the search for a feasible configuration of one solution box "
        "may take before it tries no further starting point.")
    flex_boxes: int = _opt(
        3, "count", "A group of this many touching solution boxes is a continuum when it also "
        "spans flex_extent solution widths, or when the measured pairs are not rigid.")
    flex_extent: float = _opt(
        4.0, "positive", "...that is, when its hull is wider than this many solution widths "
        "(fragments of one isolated solution stay within a few).")
    continuum_boxes: int = _opt(
        16, "count", "A group of this many touching solution boxes is a continuum whatever its "
        "width; with measured pairs that are not rigid, so is a stopped search with this many "
        "solution boxes.")
    regions_above: int = _opt(
        60, "count", "Networks of more than this many points with interval data, the default "
        "tolerance and no orientation signs are reduced region by region: each sweep reduces "
        "overlapping sub-boxes of region_points points that hold every near pair, where that "
        "costs at most half the whole box (2-D, 100 points: 12-15 s instead of 30 s).")
    region_points: int = _opt(
        50, "count", "Points of each region (see regions_above).")
    auto_axes_above: int = _opt(
        12, "count", "axes_per_sweep auto: above this many points take a subset of the axes.")
    auto_pivots: int = _opt(
        6, "count", "pivots auto: this many pivots per combination above auto_axes_above points "
        "(a sweep then costs about n^3 in 2-D and 3-D instead of n^4 and n^5).")
    auto_axes_factor: int = _opt(
        2, "count", "axes_per_sweep auto: that subset is this many times n axes per sweep "
        "(the cost of a sweep then grows as n^3 rather than n^5 in 2-D).")

    def split_components(self, n: int, connected: bool = True) -> bool:
        """Whether a network of ``n`` points that is not rigid is solved by components.

        auto splits above auto_axes_above points, and a network whose measured pairs are not
        ``connected`` whatever its size: nothing ties its parts' placements together, so a
        search of the whole covers their free motions against each other with boxes and runs
        to its budget.  A small connected flexible network (a four-bar) keeps the search of
        the whole, which traces its flex."""
        return self.components == "on" or (self.components == "auto"
                                            and (n > self.auto_axes_above or not connected))

    def pivot_count(self, n: int) -> int | None:
        """Pivots of Algorithm 1 per combination for ``n`` points (None: all of them)."""
        return self._all_auto_or(self.pivots, n, self.auto_pivots)

    def _all_auto_or(self, value, n: int, auto: int) -> int | None:
        """The rule of ``axes_per_sweep`` and ``pivots``: "all" is None (all of them), "auto"
        None up to ``auto_axes_above`` points and ``auto`` above, a number itself."""
        if value == "all":
            return None
        if value == "auto":
            return None if n <= self.auto_axes_above else auto
        return int(value)

    @classmethod
    def from_problem(cls, problem, **overrides) -> Options:
        """The problem's ``solver:`` section, overridden by ``overrides`` that are not None."""
        values = dict(problem.solver or {})
        values.update({k: v for k, v in overrides.items() if v is not None})
        return make(**values)

    def axes(self, n: int) -> int | None:
        """First-level axes per sweep for ``n`` points (None: all of them)."""
        return self._all_auto_or(self.axes_per_sweep, n, self.auto_axes_factor * n)


SPECS = {f.name: f for f in fields(Options)}
#: the rule of every option: its kind's, with its choices, optional when its default is None
RULES = {f.name: replace(KIND_RULES[f.metadata["kind"]],
                         words=f.metadata["choices"] or KIND_RULES[f.metadata["kind"]].words,
                         optional=f.default is None)
         for f in SPECS.values()}


def default(name: str) -> Any:
    f = SPECS[name]
    return None if f.default is MISSING else f.default


def check(name: str, value: Any) -> Any:
    """``value`` for option ``name`` if its :data:`RULES` entry takes it, else
    :class:`OptionError` (``name: what is wrong, got value``)."""
    if name not in RULES:
        raise OptionError(f"unknown solver option (known: {', '.join(RULES)})", option=name)
    rule = RULES[name]
    if value is None and rule.optional:
        return None
    try:
        return rule.check(value)
    except RuleError as err:
        raise OptionError(err.got(repr(value)), option=name) from None


def make(**values) -> Options:
    """Options from keyword values, each checked by :func:`check`."""
    return replace(Options(), **{k: check(k, v) for k, v in values.items()})
