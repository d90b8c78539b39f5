"""Malformed problem files, one (or more) per rule of docs/problem-format.md.

Each case marks the offending value with ``»`` right before it; :func:`expand` removes the
marker and returns the text with the 1-based line and column where the error must be reported.
"""

from __future__ import annotations

from dataclasses import dataclass

from locsolve import errors

MARK = "»"

HEAD = "locsolve: 1\ndimension: 2\npoints: [A, B, C, D]\n"
HEAD3 = "locsolve: 1\ndimension: 3\npoints: [A, B, C, D, E]\n"
ONE_DISTANCE = "distances:\n  - {pair: [A, B], value: 3}\n"
#: two 3-4-5 triangles joined by one pair, and a point never measured: solved by components,
#: two of three points each, G not determined (issue 23)
TWO_TRIANGLES = """\
locsolve: 1
name: two
dimension: 2
points: [A, B, C, D, E, F, G]
unknown_max: 20
distances:
  - {pair: [A, B], value: 3}
  - {pair: [B, C], value: 4}
  - {pair: [A, C], value: 5}
  - {pair: [D, E], value: 3}
  - {pair: [E, F], value: 4}
  - {pair: [D, F], value: 5}
  - {pair: [C, D], value: 2}
"""


@dataclass(frozen=True)
class Case:
    id: str
    text: str
    error: type[errors.ProblemError]
    field: str

    def expand(self) -> tuple[str, int, int]:
        """(text without marker, line, column) of the marked position."""
        assert self.text.count(MARK) == 1, self.id
        at = self.text.index(MARK)
        before = self.text[:at]
        line = before.count("\n") + 1
        column = at - (before.rfind("\n") + 1) + 1
        return self.text.replace(MARK, ""), line, column


def _d(entry: str) -> str:
    """A file with one distance entry (plus a valid one for unknown_max)."""
    return HEAD + "distances:\n  - " + entry + "\n"


CASES = [
    # --- unknown keys, wrong types, missing required keys -------------------------------
    Case("unknown-top-key", HEAD + "»weights: 1\n", errors.UnknownKeyError, "weights"),
    Case("unknown-distance-key", _d("{pair: [A, B], value: 3, »weight: 1}"),
         errors.UnknownKeyError, "distances[0].weight"),
    Case("unknown-orientation-key", HEAD + ONE_DISTANCE
         + "orientations:\n  - {face: [A, B], apexes: [C, D], sign: same, »note: x}\n",
         errors.UnknownKeyError, "orientations[0].note"),
    Case("unknown-solver-key", HEAD + ONE_DISTANCE + "solver: {tolerance: 0.1, »budget: 3}\n",
         errors.UnknownKeyError, "solver.budget"),
    Case("unknown-expect-key", HEAD + ONE_DISTANCE + "expect:\n  status: complete\n  »boxes: 3\n",
         errors.UnknownKeyError, "expect.boxes"),
    Case("unknown-matrix-key", "locsolve: 1\ndimension: 1\npoints: [A]\n"
         "squared_matrix: {lower: [[0]], upper: [[0]], »middle: [[0]]}\n",
         errors.UnknownKeyError, "squared_matrix.middle"),
    Case("duplicate-key", HEAD + ONE_DISTANCE + "»dimension: 3\n", errors.DuplicateKeyError,
         "dimension"),
    Case("dimension-not-a-number", "locsolve: 1\ndimension: »two\npoints: [A]\n",
         errors.WrongTypeError, "dimension"),
    Case("dimension-fraction", "locsolve: 1\ndimension: »2.5\npoints: [A]\n",
         errors.WrongTypeError, "dimension"),
    Case("dimension-zero", "locsolve: 1\ndimension: »0\npoints: [A]\n",
         errors.InvalidValueError, "dimension"),
    Case("dimension-huge", "locsolve: 1\ndimension: »100000\npoints: [A]\n",
         errors.InvalidValueError, "dimension"),
    Case("points-not-a-list", "locsolve: 1\ndimension: 2\npoints: »A\n", errors.WrongTypeError,
         "points"),
    Case("points-empty", "locsolve: 1\ndimension: 2\npoints: »[]\n", errors.InvalidValueError,
         "points"),
    Case("label-not-text", "locsolve: 1\ndimension: 2\npoints: [A, »[B]]\n",
         errors.WrongTypeError, "points[1]"),
    Case("name-not-text", HEAD + ONE_DISTANCE + "name: »[a, b]\n", errors.WrongTypeError, "name"),
    Case("distances-not-a-list", HEAD + "distances: »3\n", errors.WrongTypeError, "distances"),
    Case("squared-not-a-range", _d("{pair: [A, B], squared: »5}"), errors.WrongTypeError,
         "distances[0].squared"),
    Case("squared-three-numbers", _d("{pair: [A, B], squared: »[1, 2, 3]}"),
         errors.WrongTypeError, "distances[0].squared"),
    Case("value-quoted", _d("{pair: [A, B], value: »'3'}"), errors.WrongTypeError,
         "distances[0].value"),
    Case("value-boolean", _d("{pair: [A, B], value: »yes}"), errors.WrongTypeError,
         "distances[0].value"),
    Case("error-without-percent", _d("{pair: [A, B], value: 3, error: »0.03}"),
         errors.WrongTypeError, "distances[0].error"),
    Case("solver-bool", HEAD + ONE_DISTANCE + "solver: {orientation: »3}\n",
         errors.WrongTypeError, "solver.orientation"),
    Case("solver-max-boxes-zero", HEAD + ONE_DISTANCE + "solver: {max_boxes: »0}\n",
         errors.InvalidValueError, "solver.max_boxes"),
    Case("solver-tolerance-negative", HEAD + ONE_DISTANCE + "solver: {tolerance: »-1.0e-3}\n",
         errors.InvalidValueError, "solver.tolerance"),
    Case("solver-projection", HEAD + ONE_DISTANCE + "solver: {projection: »fast}\n",
         errors.InvalidValueError, "solver.projection"),
    # each way to break a solver option's rule (locsolve.options.RULES), at the value
    Case("solver-fraction-one", HEAD + ONE_DISTANCE + "solver: {stall: »1.5}\n",
         errors.InvalidValueError, "solver.stall"),
    Case("solver-time-limit-nan", HEAD + ONE_DISTANCE + "solver: {time_limit: ».nan}\n",
         errors.NonFiniteError, "solver.time_limit"),
    Case("solver-count-fraction", HEAD + ONE_DISTANCE + "solver:\n  max_sweeps: »2.5\n",
         errors.WrongTypeError, "solver.max_sweeps"),
    Case("solver-seed-negative", HEAD + ONE_DISTANCE + "solver: {seed: »-1}\n",
         errors.InvalidValueError, "solver.seed"),
    Case("solver-pivots-word", HEAD + ONE_DISTANCE + "solver: {pivots: »some}\n",
         errors.WrongTypeError, "solver.pivots"),
    Case("solver-choice-list", HEAD + ONE_DISTANCE + "solver: {components: »[on]}\n",
         errors.WrongTypeError, "solver.components"),
    Case("solver-tolerance-null", HEAD + ONE_DISTANCE + "solver: {tolerance: »null}\n",
         errors.WrongTypeError, "solver.tolerance"),
    Case("expect-status", HEAD + ONE_DISTANCE + "expect: {status: »done}\n",
         errors.InvalidValueError, "expect.status"),
    Case("expect-solutions-fraction", HEAD + ONE_DISTANCE + "expect: {solutions: »1.5}\n",
         errors.WrongTypeError, "expect.solutions"),
    Case("expect-rmse-negative", HEAD + ONE_DISTANCE + "expect:\n  rmse: {mds: »-0.5}\n",
         errors.InvalidValueError, "expect.rmse.mds"),
    Case("expect-methods-not-list", HEAD + ONE_DISTANCE + "expect: {methods: »mds}\n",
         errors.WrongTypeError, "expect.methods"),
    Case("missing-locsolve", "»dimension: 2\npoints: [A]\n", errors.MissingKeyError, "locsolve"),
    Case("missing-dimension", "»locsolve: 1\npoints: [A]\n", errors.MissingKeyError, "dimension"),
    Case("missing-points", "»locsolve: 1\ndimension: 2\n", errors.MissingKeyError, "points"),
    Case("missing-pair", HEAD + "distances:\n  - »{value: 3}\n", errors.MissingKeyError,
         "distances[0].pair"),
    Case("missing-sign", HEAD + ONE_DISTANCE + "orientations:\n  - »face: [A, B]\n"
         "    apexes: [C, D]\n", errors.MissingKeyError, "orientations[0].sign"),
    Case("missing-unknown-max", "»locsolve: 1\ndimension: 2\npoints: [A, B, C]\n"
         "distances:\n  - {pair: [A, B], value: 0}\n", errors.MissingKeyError, "unknown_max"),
    # --- pairs ---------------------------------------------------------------------------
    Case("pair-unknown-point", _d("{pair: [A, »Z], value: 3}"), errors.UnknownPointError,
         "distances[0].pair[1]"),
    Case("pair-same-point", _d("{pair: »[B, B], value: 3}"), errors.RepeatedPointError,
         "distances[0].pair"),
    Case("pair-one-point", _d("{pair: »[B], value: 3}"), errors.WrongTypeError,
         "distances[0].pair"),
    Case("pair-listed-twice", HEAD + "distances:\n  - {pair: [A, B], value: 3}\n"
         "  - {pair: »[B, A], value: 4}\n", errors.DuplicatePairError, "distances[1].pair"),
    Case("points-repeated", "locsolve: 1\ndimension: 2\npoints: [A, B, »A]\n",
         errors.RepeatedPointError, "points[2]"),
    # --- distance values -------------------------------------------------------------------
    Case("value-negative", _d("{pair: [A, B], value: »-3}"), errors.NegativeDistanceError,
         "distances[0].value"),
    Case("squared-negative", _d("{pair: [A, B], squared: [»-1, 4]}"),
         errors.NegativeDistanceError, "distances[0].squared[0]"),
    Case("range-negative", _d("{pair: [A, B], range: [1, »-2]}"), errors.NegativeDistanceError,
         "distances[0].range[1]"),
    Case("tolerance-negative", _d("{pair: [A, B], value: 3, tolerance: »-0.1}"),
         errors.NegativeDistanceError, "distances[0].tolerance"),
    Case("unknown-max-negative", HEAD + "unknown_max: »-100\n", errors.NegativeDistanceError,
         "unknown_max"),
    Case("squared-lower-above-upper", _d("{pair: [A, B], squared: »[5, 3]}"),
         errors.EmptyRangeError, "distances[0].squared"),
    Case("range-lower-above-upper", _d("{pair: [A, B], range: »[3.5, 3.4]}"),
         errors.EmptyRangeError, "distances[0].range"),
    Case("value-nan", _d("{pair: [A, B], value: ».nan}"), errors.NonFiniteError,
         "distances[0].value"),
    Case("squared-infinite", _d("{pair: [A, B], squared: [1, ».inf]}"), errors.NonFiniteError,
         "distances[0].squared[1]"),
    Case("range-nan-word", _d("{pair: [A, B], range: [»nan, 2]}"), errors.NonFiniteError,
         "distances[0].range[0]"),
    Case("unknown-max-infinite", HEAD + "unknown_max: ».inf\n", errors.NonFiniteError,
         "unknown_max"),
    Case("value-huge-integer", _d("{pair: [A, B], value: »1" + "0" * 5000 + "}"),
         errors.NonFiniteError, "distances[0].value"),
    Case("value-square-overflows", _d("{pair: [A, B], value: »1.0e+200}"),
         errors.NonFiniteError, "distances[0].value"),
    Case("unknown-max-square-overflows", HEAD + "unknown_max: »1.0e+300\n",
         errors.NonFiniteError, "unknown_max"),
    Case("anchor-nan", HEAD + ONE_DISTANCE + "anchors:\n  A: [0, ».nan]\n",
         errors.NonFiniteError, "anchors.A[1]"),
    Case("error-zero", _d("{pair: [A, B], value: 3, error: »0%}"), errors.ErrorPercentError,
         "distances[0].error"),
    Case("error-hundred", _d("{pair: [A, B], value: 3, error: »100%}"), errors.ErrorPercentError,
         "distances[0].error"),
    Case("error-above-hundred", _d("{pair: [A, B], value: 3, error: »120%}"),
         errors.ErrorPercentError, "distances[0].error"),
    Case("error-negative", _d("{pair: [A, B], value: 3, error: »-3%}"), errors.ErrorPercentError,
         "distances[0].error"),
    Case("form-none", _d("»{pair: [A, B]}"), errors.DistanceFormError, "distances[0]"),
    Case("form-two", _d("»{pair: [A, B], value: 3, squared: [9, 9]}"), errors.DistanceFormError,
         "distances[0]"),
    Case("form-three", _d("»{pair: [A, B], value: 3, squared: [9, 9], range: [3, 3]}"),
         errors.DistanceFormError, "distances[0]"),
    Case("tolerance-with-range", _d("{pair: [A, B], range: [3, 4], »tolerance: 0.1}"),
         errors.DistanceFormError, "distances[0].tolerance"),
    Case("tolerance-and-error", _d("{pair: [A, B], value: 3, tolerance: 0.1, »error: 3%}"),
         errors.DistanceFormError, "distances[0].error"),
    # --- squared_matrix ---------------------------------------------------------------------
    Case("matrix-rows", "locsolve: 1\ndimension: 2\npoints: [A, B]\n"
         "squared_matrix:\n  lower: »[[0, 1]]\n  upper: [[0, 2], [2, 0]]\n",
         errors.MatrixShapeError, "squared_matrix.lower"),
    Case("matrix-columns", "locsolve: 1\ndimension: 2\npoints: [A, B]\n"
         "squared_matrix:\n  lower: [[0, 1], [1, 0]]\n  upper: [[0, 2], »[2]]\n",
         errors.MatrixShapeError, "squared_matrix.upper[1]"),
    Case("matrix-asymmetric", "locsolve: 1\ndimension: 2\npoints: [A, B]\n"
         "squared_matrix:\n  lower: [[0, 1], [»1.5, 0]]\n  upper: [[0, 2], [2, 0]]\n",
         errors.AsymmetricMatrixError, "squared_matrix.lower[1][0]"),
    Case("matrix-diagonal", "locsolve: 1\ndimension: 2\npoints: [A, B]\n"
         "squared_matrix:\n  lower: [[0, 1], [1, 0]]\n  upper: [[0, 2], [2, »3]]\n",
         errors.DiagonalError, "squared_matrix.upper[1][1]"),
    Case("matrix-empty-range", "locsolve: 1\ndimension: 2\npoints: [A, B]\n"
         "squared_matrix:\n  lower: [[0, 3], [3, 0]]\n  upper: [[0, »2], [2, 0]]\n",
         errors.EmptyRangeError, "squared_matrix.upper[0][1]"),
    Case("matrix-negative", "locsolve: 1\ndimension: 2\npoints: [A, B]\n"
         "squared_matrix:\n  lower: [[0, »-1], [-1, 0]]\n  upper: [[0, 2], [2, 0]]\n",
         errors.NegativeDistanceError, "squared_matrix.lower[0][1]"),
    Case("matrix-half-null", "locsolve: 1\ndimension: 2\npoints: [A, B]\nunknown_max: 5\n"
         "squared_matrix:\n  lower: [[0, »null], [null, 0]]\n  upper: [[0, 2], [2, 0]]\n",
         errors.DistanceFormError, "squared_matrix.lower[0][1]"),
    Case("matrix-and-list", "locsolve: 1\ndimension: 2\npoints: [A, B]\n"
         "distances:\n  - {pair: [A, B], value: 3}\n"
         "»squared_matrix:\n  lower: [[0, 1], [1, 0]]\n  upper: [[0, 2], [2, 0]]\n",
         errors.ConflictingKeysError, "squared_matrix"),
    # --- orientations -----------------------------------------------------------------------
    Case("face-too-big", HEAD + ONE_DISTANCE
         + "orientations:\n  - {face: »[A, B, C], apexes: [C, D], sign: same}\n",
         errors.FaceSizeError, "orientations[0].face"),
    Case("face-too-small-3d", HEAD3 + ONE_DISTANCE
         + "orientations:\n  - {face: »[A, B], apexes: [C, D], sign: same}\n",
         errors.FaceSizeError, "orientations[0].face"),
    Case("face-repeated-point", HEAD + ONE_DISTANCE
         + "orientations:\n  - {face: »[A, A], apexes: [C, D], sign: same}\n",
         errors.RepeatedPointError, "orientations[0].face"),
    Case("face-unknown-point", HEAD + ONE_DISTANCE
         + "orientations:\n  - {face: [A, »Q], apexes: [C, D], sign: same}\n",
         errors.UnknownPointError, "orientations[0].face[1]"),
    Case("apexes-equal", HEAD + ONE_DISTANCE
         + "orientations:\n  - {face: [A, B], apexes: »[C, C], sign: same}\n",
         errors.ApexError, "orientations[0].apexes"),
    Case("apex-in-face", HEAD + ONE_DISTANCE
         + "orientations:\n  - {face: [A, B], apexes: [C, »B], sign: same}\n",
         errors.ApexError, "orientations[0].apexes[1]"),
    Case("apexes-three", HEAD + ONE_DISTANCE
         + "orientations:\n  - {face: [A, B], apexes: »[C, D, A], sign: same}\n",
         errors.ApexError, "orientations[0].apexes"),
    Case("apex-unknown", HEAD + ONE_DISTANCE
         + "orientations:\n  - {face: [A, B], apexes: [»X, D], sign: same}\n",
         errors.UnknownPointError, "orientations[0].apexes[0]"),
    Case("sign-two", HEAD + ONE_DISTANCE
         + "orientations:\n  - {face: [A, B], apexes: [C, D], sign: »2}\n",
         errors.SignError, "orientations[0].sign"),
    Case("sign-word", HEAD + ONE_DISTANCE
         + "orientations:\n  - {face: [A, B], apexes: [C, D], sign: »left}\n",
         errors.SignError, "orientations[0].sign"),
    Case("sign-fraction", HEAD + ONE_DISTANCE
         + "orientations:\n  - {face: [A, B], apexes: [C, D], sign: »0.5}\n",
         errors.SignError, "orientations[0].sign"),
    Case("orientation-twice", HEAD + ONE_DISTANCE
         + "orientations:\n  - {face: [A, B], apexes: [C, D], sign: same}\n"
         + "  - »{face: [B, A], apexes: [D, C], sign: opposite}\n",
         errors.DuplicateOrientationError, "orientations[1]"),
    # --- directions and bearings ------------------------------------------------------------
    Case("direction-azimuth-in-2d", HEAD + ONE_DISTANCE
         + "directions:\n  - {pair: [A, B], »azimuth: 1, elevation: 0}\n",
         errors.DirectionFormError, "directions[0].azimuth"),
    Case("direction-angle-in-3d", HEAD3 + ONE_DISTANCE
         + "directions:\n  - {pair: [A, B], »angle: 1}\n",
         errors.DirectionFormError, "directions[0].angle"),
    Case("direction-missing-elevation", HEAD3 + ONE_DISTANCE
         + "directions:\n  - »{pair: [A, B], azimuth: 1}\n",
         errors.MissingKeyError, "directions[0].elevation"),
    Case("direction-unit", HEAD + ONE_DISTANCE
         + "directions:\n  - {pair: [A, B], angle: 1, unit: »grad}\n",
         errors.InvalidValueError, "directions[0].unit"),
    Case("direction-sigma-negative", HEAD + ONE_DISTANCE
         + "directions:\n  - {pair: [A, B], angle: 1, sigma: »-0.1}\n",
         errors.InvalidValueError, "directions[0].sigma"),
    Case("direction-twice", HEAD + ONE_DISTANCE
         + "directions:\n  - {pair: [A, B], angle: 1}\n  - {pair: »[A, B], angle: 2}\n",
         errors.DuplicatePairError, "directions[1].pair"),
    Case("direction-in-1d", "locsolve: 1\ndimension: 1\npoints: [A, B]\n" + ONE_DISTANCE
         + "directions: »[{pair: [A, B], angle: 1}]\n", errors.DirectionFormError, "directions"),
    Case("bearing-in-3d", HEAD3 + ONE_DISTANCE + "bearings:\n  »- {pair: [A, B], angle: 1}\n",
         errors.DirectionFormError, "bearings"),
    Case("bearing-unknown-point", HEAD + ONE_DISTANCE
         + "bearings:\n  - {pair: [»K, B], angle: 1}\n", errors.UnknownPointError,
         "bearings[0].pair[0]"),
    Case("bearing-angle-text", HEAD + ONE_DISTANCE
         + "bearings:\n  - {pair: [A, B], angle: »north}\n", errors.WrongTypeError,
         "bearings[0].angle"),
    # --- angles (more, with their messages: tests/io/test_angles_io.py) --------------------------
    Case("angle-unknown-key", HEAD + ONE_DISTANCE
         + "angles:\n  - {at: A, between: [B, C], value: 1, »colour: red}\n",
         errors.UnknownKeyError, "angles[0].colour"),
    Case("angle-missing-between", HEAD + ONE_DISTANCE + "angles:\n  - »{at: A, value: 1}\n",
         errors.MissingKeyError, "angles[0].between"),
    Case("angle-unknown-point", HEAD + ONE_DISTANCE
         + "angles:\n  - {at: »K, between: [B, C], value: 1}\n", errors.UnknownPointError,
         "angles[0].at"),
    Case("angle-at-in-between", HEAD + ONE_DISTANCE
         + "angles:\n  - {at: A, between: »[B, A], value: 1}\n", errors.RepeatedPointError,
         "angles[0].between"),
    Case("angle-between-same-point", HEAD + ONE_DISTANCE
         + "angles:\n  - {at: A, between: »[B, B], value: 1}\n", errors.RepeatedPointError,
         "angles[0].between"),
    Case("angle-between-one-point", HEAD + ONE_DISTANCE
         + "angles:\n  - {at: A, between: »[B], value: 1}\n", errors.WrongTypeError,
         "angles[0].between"),
    Case("angle-twice", HEAD + ONE_DISTANCE
         + "angles:\n  - {at: A, between: [B, C], value: 1}\n"
         + "  - »{at: A, between: [C, B], range: [0.5, 1], signed: true}\n",
         errors.DuplicatePairError, "angles[1]"),
    Case("angle-no-form", HEAD + ONE_DISTANCE + "angles:\n  - »{at: A, between: [B, C]}\n",
         errors.AngleError, "angles[0]"),
    Case("angle-two-forms", HEAD + ONE_DISTANCE
         + "angles:\n  - »{at: A, between: [B, C], value: 1, range: [0.5, 1]}\n",
         errors.AngleError, "angles[0]"),
    Case("angle-tolerance-with-range", HEAD + ONE_DISTANCE
         + "angles:\n  - {at: A, between: [B, C], range: [0.5, 1], »tolerance: 0.1}\n",
         errors.AngleError, "angles[0].tolerance"),
    Case("angle-empty-range", HEAD + ONE_DISTANCE
         + "angles:\n  - {at: A, between: [B, C], range: »[1, 0.5]}\n", errors.EmptyRangeError,
         "angles[0].range"),
    Case("angle-range-text", HEAD + ONE_DISTANCE
         + "angles:\n  - {at: A, between: [B, C], range: [»wide, 1]}\n", errors.WrongTypeError,
         "angles[0].range[0]"),
    Case("angle-nan", HEAD + ONE_DISTANCE
         + "angles:\n  - {at: A, between: [B, C], value: ».nan}\n", errors.NonFiniteError,
         "angles[0].value"),
    Case("angle-unsigned-above-180", HEAD + ONE_DISTANCE
         + "angles:\n  - {at: A, between: [B, C], value: »200, unit: deg}\n", errors.AngleError,
         "angles[0].value"),
    Case("angle-unsigned-below-0", HEAD + ONE_DISTANCE
         + "angles:\n  - {at: A, between: [B, C], range: »[-0.1, 0.1]}\n", errors.AngleError,
         "angles[0].range"),
    Case("angle-signed-in-3d", HEAD3 + ONE_DISTANCE
         + "angles:\n  - {at: A, between: [B, C], value: 1, signed: »true}\n",
         errors.AngleError, "angles[0].signed"),
    Case("angle-signed-too-wide", HEAD + ONE_DISTANCE
         + "angles:\n  - {at: A, between: [B, C], range: »[-10, 355], signed: true, unit: deg}\n",
         errors.AngleError, "angles[0].range"),
    Case("angle-signed-past-360", HEAD + ONE_DISTANCE
         + "angles:\n  - {at: A, between: [B, C], range: »[355, 365], signed: true, unit: deg}\n",
         errors.AngleError, "angles[0].range"),
    Case("angle-signed-not-boolean", HEAD + ONE_DISTANCE
         + "angles:\n  - {at: A, between: [B, C], value: 1, signed: »maybe}\n",
         errors.WrongTypeError, "angles[0].signed"),
    Case("angle-unit", HEAD + ONE_DISTANCE
         + "angles:\n  - {at: A, between: [B, C], value: 1, unit: »grad}\n",
         errors.InvalidValueError, "angles[0].unit"),
    Case("angle-negative-tolerance", HEAD + ONE_DISTANCE
         + "angles:\n  - {at: A, between: [B, C], value: 1, tolerance: »-0.1}\n",
         errors.InvalidValueError, "angles[0].tolerance"),
    Case("angle-negative-sigma", HEAD + ONE_DISTANCE
         + "angles:\n  - {at: A, between: [B, C], value: 1, sigma: »-0.1}\n",
         errors.InvalidValueError, "angles[0].sigma"),
    Case("angles-not-a-list", HEAD + ONE_DISTANCE + "angles: »{at: A, between: [B, C]}\n",
         errors.WrongTypeError, "angles"),
    # --- coordinates --------------------------------------------------------------------------
    Case("anchor-length", HEAD + ONE_DISTANCE + "anchors:\n  A: »[0.0]\n",
         errors.CoordinateLengthError, "anchors.A"),
    Case("truth-length", HEAD + ONE_DISTANCE + "truth:\n  A: [0, 0]\n  B: »[1, 2, 3]\n",
         errors.CoordinateLengthError, "truth.B"),
    Case("truth-length-3d", HEAD3 + ONE_DISTANCE + "truth:\n  C: »[1, 2]\n",
         errors.CoordinateLengthError, "truth.C"),
    Case("anchor-unknown-point", HEAD + ONE_DISTANCE + "anchors:\n  »Z: [0, 0]\n",
         errors.UnknownPointError, "anchors.Z"),
    Case("truth-not-list", HEAD + ONE_DISTANCE + "truth:\n  A: »0\n", errors.WrongTypeError,
         "truth.A"),
    # --- the document ------------------------------------------------------------------------
    Case("yaml-unclosed-list", "locsolve: 1\ndimension: 2\npoints: [A, B\n»", errors.YamlSyntaxError,
         "yaml"),
    Case("yaml-bad-indent", "locsolve: 1\ndimension: 2\n points»: [A, B]\n",
         errors.YamlSyntaxError, "yaml"),
    Case("yaml-tab", "locsolve: 1\n»\tdimension: 2\n", errors.YamlSyntaxError, "yaml"),
    Case("yaml-two-documents", "locsolve: 1\n»---\ndimension: 2\n", errors.YamlSyntaxError, "yaml"),
    Case("yaml-control-character", "locsolve: 1\nname: »\x07\n", errors.YamlSyntaxError, "yaml"),
    Case("not-a-mapping-list", "»- locsolve: 1\n- dimension: 2\n", errors.NotAMappingError,
         "document"),
    Case("not-a-mapping-scalar", "»just some words\n", errors.NotAMappingError, "document"),
    Case("future-version", "locsolve: »2\ndimension: 2\npoints: [A]\nfuture_key: 1\n",
         errors.FormatVersionError, "locsolve"),
    Case("version-zero", "locsolve: »0\n", errors.FormatVersionError, "locsolve"),
    Case("version-text", "locsolve: »one\n", errors.WrongTypeError, "locsolve"),
    Case("comments-only", "»# nothing here\n\n", errors.EmptyFileError, "file"),
]
