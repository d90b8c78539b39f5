"""Angles (issue 27): the angle data, the contractor's soundness against known truth and its
plain-loop reference, the signs signed angles imply, and solves with angles."""

from __future__ import annotations

import math

import numpy as np
import pytest

from locsolve import solve
from locsolve.angles import all_angles, cos_table, from_bearings, orientations, sign, unsigned
from locsolve.bounds.angle import Angles, revise
from locsolve.embed import orientation_sign
from locsolve.estimate import _AngleTerms, angle_residuals
from locsolve.graph import rigidity
from locsolve.problem import Angle, Bearing, Problem, check_problem
from locsolve.uncertainty import angle_cells, enclosure

# --- the data ------------------------------------------------------------------------------


def _angle_at(X, p, a, b, signed):
    u, v = X[a] - X[p], X[b] - X[p]
    if X.shape[1] == 2:
        t = math.atan2(u[0] * v[1] - u[1] * v[0], float(u @ v))
        return t if signed else abs(t)
    return math.atan2(float(np.linalg.norm(np.cross(u, v))), float(u @ v))


def test_unsigned_folds_a_signed_range():
    assert unsigned(Angle(0, (1, 2), 0.2, 0.5, signed=True)) == (0.2, 0.5)
    assert unsigned(Angle(0, (1, 2), -0.5, -0.2, signed=True)) == pytest.approx((0.2, 0.5))
    assert unsigned(Angle(0, (1, 2), -0.1, 0.3, signed=True)) == pytest.approx((0.0, 0.3))
    lo, hi = unsigned(Angle(0, (1, 2), 3.0, 3.3, signed=True))  # across pi
    assert lo == pytest.approx(2 * math.pi - 3.3) and hi == math.pi
    assert unsigned(Angle(0, (1, 2), -4.0, 3.0, signed=True)) == (0.0, math.pi)


def test_sign_is_decided_only_clear_of_zero_and_pi():
    assert sign(Angle(0, (1, 2), 0.2, 0.5, signed=True)) == 1
    assert sign(Angle(0, (1, 2), -0.5, -0.2, signed=True)) == -1
    assert sign(Angle(0, (1, 2), 3.5, 4.0, signed=True)) == -1  # past pi: clockwise
    assert sign(Angle(0, (1, 2), -0.1, 0.2, signed=True)) == 0
    assert sign(Angle(0, (1, 2), 3.0, 3.3, signed=True)) == 0
    assert sign(Angle(0, (1, 2), 0.2, 0.5)) == 0  # unsigned


def test_bearings_at_one_point_become_signed_angles_that_the_truth_meets():
    rng = np.random.default_rng(5)
    X = rng.uniform(0, 10, size=(6, 2))
    heading = rng.uniform(-math.pi, math.pi, size=6)
    bearings = []
    for i, j in [(0, 1), (0, 2), (0, 3), (4, 5), (4, 1), (5, 0)]:
        d = X[j] - X[i]
        noise = float(np.clip(rng.normal() * 0.01, -0.03, 0.03))
        bearings.append(Bearing((i, j), math.atan2(d[1], d[0]) - heading[i] + noise, 0.01))
    p = Problem(tuple("ABCDEF"), 2, np.zeros((6, 6)), np.zeros((6, 6)),
                np.zeros((6, 6), bool), 0.0, bearings=tuple(bearings))
    angles = from_bearings(p)
    assert len(angles) == 3 + 1  # three pairs at A, one at E, none at F (one bearing)
    for a in angles:
        t = _angle_at(X, a.at, *a.between, signed=True)
        # modulo 2 pi
        assert any(a.lower - 1e-12 <= t + m * 2 * math.pi <= a.upper + 1e-12 for m in (-1, 0, 1))
        assert a.upper - a.lower == pytest.approx(2 * 3 * 0.02)
    # an angle given at that point is left to it
    given = Angle(0, (2, 1), 0.0, math.pi)
    p.angles = (given,)
    assert len(all_angles(p)) == 1 + 2 + 1


def test_check_problem_rules_for_angles():
    base = dict(labels=("A", "B", "C"), dimension=2, lower=np.zeros((3, 3)),
                upper=np.zeros((3, 3)), measured=np.zeros((3, 3), bool), unknown_max=0.0)
    for bad in (Angle(0, (0, 1), 0.1, 0.2), Angle(0, (1, 2), 0.3, 0.2),
                Angle(0, (1, 2), -0.1, 0.2), Angle(0, (1, 2), 0.1, 3.5),
                Angle(0, (1, 2), -7.0, 0.2, signed=True), Angle(0, (1, 2), -3.0, 3.5, signed=True)):
        with pytest.raises(ValueError):
            check_problem(Problem(**base, angles=(bad,)))
    check_problem(Problem(**base, angles=(Angle(0, (1, 2), -3.0, 3.2, signed=True),)))
    base3 = dict(base, dimension=3)
    with pytest.raises(ValueError):
        check_problem(Problem(**base3, angles=(Angle(0, (1, 2), 0.1, 0.2, signed=True),)))


# --- the contractor ------------------------------------------------------------------------


def _random_case(rng, q):
    """A random triangle (sometimes degenerate), an angle range around its angle at P and a
    box of squared distances around its three pairs: (a, b, s), c, truth."""
    X = rng.normal(size=(3, q))
    kind = rng.integers(4)
    if kind == 0:  # collinear: the angle 0 or pi
        X[2] = X[0] + (X[1] - X[0]) * rng.uniform(-2, 2)
    elif kind == 1:  # nearly so
        X[2] = X[0] + (X[1] - X[0]) * rng.uniform(-2, 2) + 1e-7 * rng.normal(size=q)
    u, v = X[1] - X[0], X[2] - X[0]
    truth = (float(u @ u), float(v @ v), float((X[1] - X[2]) @ (X[1] - X[2])))
    theta = _angle_at(X, 0, 1, 2, signed=False)
    w = float(rng.choice([0.0, 1e-9, 1e-4, 0.05, 1.0]))
    lo, hi = max(theta - w * rng.uniform(), 0.0), min(theta + w * rng.uniform(), math.pi)
    _, c_lo, c_hi = cos_table([Angle(0, (1, 2), lo, hi)])

    def box(x):
        ww = float(rng.choice([0.0, 1e-12, 1e-3, 0.5, 20.0]))
        return np.array([max(x - ww * rng.uniform(), 0.0)]), np.array([x + ww * rng.uniform()])

    return tuple(box(x) for x in truth), (c_lo, c_hi), truth


@pytest.mark.parametrize("q", [2, 3])
def test_revise_keeps_the_truth(q):
    """Soundness: 3000 random triangles (a third collinear or nearly), angle ranges of widths
    0 to 1 rad around the true angle and boxes of widths 0 to 20 around the true squared
    distances: the truth stays in the narrowed box, and the box is never called empty."""
    rng = np.random.default_rng(100 + q)
    gained = 0
    for _ in range(3000):
        (A, B, S), C, truth = _random_case(rng, q)
        a, b, s, empty = revise(A, B, S, C)
        assert not empty[0]
        for (lo, hi), x in zip((a, b, s), truth):
            assert lo[0] <= x <= hi[0]
        gained += sum(float(o[1][0] - o[0][0]) > float(n[1][0] - n[0][0]) for o, n in
                      zip((A, B, S), (a, b, s)))
    assert gained > 1000  # and it does reduce


def test_revise_empties_a_box_the_angle_misses():
    # P at the origin, A at distance 1, B at distance 1, |AB|^2 in [1.9, 2.1] (90 degrees):
    # an angle of 30 degrees cannot hold
    one = (np.array([1.0]), np.array([1.0]))
    S = (np.array([1.9]), np.array([2.1]))
    _, c_lo, c_hi = cos_table([Angle(0, (1, 2), math.radians(29), math.radians(31))])
    assert revise(one, one, S, (c_lo, c_hi))[3][0]
    _, c_lo, c_hi = cos_table([Angle(0, (1, 2), math.radians(89), math.radians(91))])
    _, _, s, empty = revise(one, one, S, (c_lo, c_hi))
    assert not empty[0] and s[0][0] > 1.9 and s[1][0] < 2.1  # narrowed to about 2 +- 0.035


def _revise_loop(A, B, S, C):
    """The plain-loop reference of :func:`revise`: one triangle at a time, every bound by
    Python floats with ``math.nextafter`` (the same formulas, written out)."""
    dn = lambda x: math.nextafter(x, -math.inf)  # noqa: E731
    upr = lambda x: math.nextafter(x, math.inf)  # noqa: E731

    def sq(lo, hi):
        return max(dn(math.sqrt(max(lo, 0.0))), 0.0), upr(math.sqrt(max(hi, 0.0)))

    def mul(x, y):
        p = [x[0] * y[0], x[0] * y[1], x[1] * y[0], x[1] * y[1]]
        return dn(min(p)), upr(max(p))

    def law_hi(a, b, c):
        root = mul(sq(a, a), sq(b, b))
        return upr(upr(a + b) - mul((2 * c, 2 * c), root)[0])

    def edge(x0, ylo, yhi, c, kk):
        r = sq(x0, x0)
        cx_lo, cx_hi = dn(c * r[0]), upr(c * r[1])
        dist = max(dn(ylo - cx_hi), dn(cx_lo - yhi), 0.0)
        return dn(dn(x0 * kk) + dn(dist * dist))

    def forward(a, b, s, c):
        hi = max(law_hi(x, y, c[0]) for x in a for y in b)
        root = mul(sq(a[0], a[0]), sq(b[0], b[0]))
        t = mul((2 * c[1], 2 * c[1]), root)
        corner = dn(dn(a[0] + b[0]) - t[1])
        cp = max(c[1], 0.0)
        kk = max(dn(1.0 - upr(cp * cp)), 0.0)
        Y, X = sq(*b), sq(*a)
        edges = min(edge(a[0], *Y, cp, kk), edge(a[1], *Y, cp, kk),
                    edge(b[0], *X, cp, kk), edge(b[1], *X, cp, kk))
        lo = max(corner if c[1] <= 0.0 else edges, 0.0)
        return max(s[0], lo), min(s[1], hi)

    def backward(a, b, s, c):
        cy = mul(c, sq(*b))
        c2 = (0.0 if c[0] <= 0.0 <= c[1] else max(dn(min(c[0] ** 2, c[1] ** 2)), 0.0),
              upr(max(c[0] ** 2, c[1] ** 2)))
        k = (max(dn(1.0 - c2[1]), 0.0), upr(1.0 - c2[0]))
        bk = mul(b, k)
        d = (dn(s[0] - bk[1]), upr(s[1] - bk[0]))
        r = sq(*d)
        parts = [(dn(cy[0] - r[1]), upr(cy[1] - r[0])), (dn(cy[0] + r[0]), upr(cy[1] + r[1]))]
        X = sq(*a)
        kept = [(max(X[0], lo), min(X[1], hi)) for lo, hi in parts]
        kept = [p for p in kept if p[0] <= p[1]]
        if not kept or d[1] < 0.0:
            return a, True
        lo, hi = max(min(p[0] for p in kept), 0.0), max(p[1] for p in kept)
        out = (max(a[0], dn(lo * lo)), min(a[1], upr(hi * hi)))
        return out, out[0] > out[1]

    s = forward(A, B, S, C)
    empty = s[0] > s[1]
    s = (s[0], max(s))
    a, ea = backward(A, B, s, C)
    a = (a[0], max(a))
    b, eb = backward(B, a, s, C)
    return a, (b[0], max(b)), s, empty or ea or eb


def test_revise_equals_its_plain_loop_reference():
    rng = np.random.default_rng(7)
    cases = [_random_case(rng, int(rng.choice([2, 3]))) for _ in range(400)]
    A = tuple(np.concatenate([c[0][0][e] for c in cases]) for e in (0, 1))
    B = tuple(np.concatenate([c[0][1][e] for c in cases]) for e in (0, 1))
    S = tuple(np.concatenate([c[0][2][e] for c in cases]) for e in (0, 1))
    C = tuple(np.concatenate([c[1][e] for c in cases]) for e in (0, 1))
    a, b, s, empty = revise(A, B, S, C)
    for k in range(len(cases)):
        ref = _revise_loop(*(tuple(float(x[e][k]) for e in (0, 1)) for x in (A, B, S, C)))
        if ref[3] or empty[k]:
            assert bool(ref[3]) == bool(empty[k])
            continue
        for got, want in zip((a, b, s), ref[:3]):
            assert (float(got[0][k]), float(got[1][k])) == want


def test_the_contractor_on_a_network_keeps_the_truth_and_tightens():
    rng = np.random.default_rng(11)
    for q in (2, 3):
        for _ in range(20):
            n = 8
            X = rng.uniform(0, 10, size=(n, q))
            D = ((X[:, None] - X[None]) ** 2).sum(-1)
            lo, hi = D * rng.uniform(0.5, 1.0, D.shape), D * rng.uniform(1.0, 1.5, D.shape)
            lo, hi = np.minimum(lo, lo.T), np.maximum(hi, hi.T)
            np.fill_diagonal(lo, 0.0)
            np.fill_diagonal(hi, 0.0)
            angles = []
            for _ in range(10):
                p, a, b = rng.choice(n, 3, replace=False)
                t = _angle_at(X, p, a, b, signed=False)
                angles.append(Angle(int(p), (int(a), int(b)), max(t - 0.01, 0.0),
                                    min(t + 0.01, math.pi)))
            step = Angles(*cos_table(angles))(lo, hi)
            assert not step.empty
            assert (step.lower <= D + 1e-12 * D.max()).all() and (step.upper >= D).all()
            assert (step.upper - step.lower).sum() < (hi - lo).sum()


# --- the signs and the rows ----------------------------------------------------------------


def test_signed_angles_imply_the_truths_orientation_signs():
    rng = np.random.default_rng(3)
    for _ in range(30):
        n = 7
        X = rng.uniform(0, 10, size=(n, 2))
        angles = []
        for _ in range(8):
            p, a, b = (int(v) for v in rng.choice(n, 3, replace=False))
            t = _angle_at(X, p, a, b, signed=True)
            angles.append(Angle(p, (a, b), t - 0.01, t + 0.01, signed=True))
        anchors = {0: X[0], 1: X[1], 2: X[2]}
        p = Problem(tuple(f"P{i}" for i in range(n)), 2, np.zeros((n, n)), np.zeros((n, n)),
                    np.zeros((n, n), bool), 0.0, angles=tuple(angles), anchors=anchors)
        for o in orientations(p):
            assert orientation_sign(X, o.face, o.apexes) == o.sign


def test_angle_rows_are_the_gradients_of_the_angles():
    rng = np.random.default_rng(2)
    X = rng.normal(size=(6, 3))
    triples = np.array([[0, 1, 2], [3, 4, 5]])
    from locsolve.graph import angle_rows

    R = angle_rows(X, triples)
    for k, (p, a, b) in enumerate(triples):
        def cos(Y, p=p, a=a, b=b):
            u, v = Y[a] - Y[p], Y[b] - Y[p]
            return float(u @ v / np.linalg.norm(u) / np.linalg.norm(v))
        num = np.zeros(X.size)
        for j in range(X.size):
            Y = X.copy().ravel()
            Y[j] += 1e-6
            hi = cos(Y.reshape(X.shape))
            Y[j] -= 2e-6
            num[j] = (hi - cos(Y.reshape(X.shape))) / 2e-6
        assert np.abs(num - R[k]).max() < 1e-7


@pytest.mark.parametrize("q,signed", [(2, True), (2, False), (3, False)])
def test_the_estimates_angle_derivatives(q, signed):
    rng = np.random.default_rng(4)
    X = rng.normal(size=(5, q))
    t = _AngleTerms(np.array([[0, 1, 2], [3, 4, 1]]), np.array([0.3, 1.0]), np.ones(2),
                    np.array([signed, signed]))
    _, G = angle_residuals(X, t)
    for k in range(2):
        for x in range(3):
            for c in range(q):
                Y = X.copy()
                Y[t.points[k, x], c] += 1e-6
                hi = angle_residuals(Y, t, jacobian=False)[0][k]
                Y[t.points[k, x], c] -= 2e-6
                lo = angle_residuals(Y, t, jacobian=False)[0][k]
                assert abs((hi - lo) / 2e-6 - G[k, x, c]) < 1e-6


def test_angles_make_a_flex_rigid():
    # a quadrilateral: four ranges in 2-D flex; one angle at a corner makes it rigid
    m = np.zeros((4, 4), bool)
    for i, k in [(0, 1), (1, 2), (2, 3), (3, 0)]:
        m[i, k] = m[k, i] = True
    assert not rigidity(m, 2).rigid
    assert rigidity(m, 2, angles=np.array([[0, 1, 3]])).rigid


# --- the cells of the enclosure ------------------------------------------------------------


def test_angle_cells_never_drop_the_truths_cell():
    rng = np.random.default_rng(9)
    for _ in range(50):
        X = rng.uniform(0, 10, size=(5, 2))
        Xlo, Xhi = X - rng.uniform(0, 1, X.shape), X + rng.uniform(0, 1, X.shape)
        Xlo[:2], Xhi[:2] = X[:2], X[:2]  # two anchors
        angles = []
        for _ in range(6):
            p, a, b = (int(v) for v in rng.choice(5, 3, replace=False))
            t = _angle_at(X, p, a, b, signed=False)
            angles.append(Angle(p, (a, b), max(t - 0.005, 0), min(t + 0.005, math.pi)))
        grid = 8
        ok = angle_cells(Xlo, Xhi, cos_table(angles), grid)
        cell = np.floor((X - Xlo) / np.where(Xhi > Xlo, Xhi - Xlo, 1.0) * grid).astype(int)
        cell = np.clip(cell, 0, grid - 1)
        for i in range(5):
            assert ok[i, cell[i, 0] * grid + cell[i, 1]]


def test_the_enclosure_with_angles_holds_the_truth_and_is_tighter():
    rng = np.random.default_rng(12)
    L = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 8.0], [0.0, 8.0]])
    P = np.array([[4.0, 3.0]])
    X = np.vstack([L, P])
    D = ((X[:, None] - X[None]) ** 2).sum(-1)
    d = np.sqrt(D)
    lo, hi = np.maximum(d - 0.45, 0) ** 2, (d + 0.45) ** 2
    lo[:4, :4], hi[:4, :4] = D[:4, :4], D[:4, :4]
    fixed = {i: (L[i], 0.0) for i in range(4)}
    angles = []
    for a, b in [(0, 1), (1, 2), (2, 3), (0, 2)]:
        t = _angle_at(X, 4, a, b, signed=False) + float(rng.uniform(-0.01, 0.01))
        angles.append(Angle(4, (a, b), t - 0.015, t + 0.015))
    plain = enclosure(lo, hi, 2, fixed)
    with_angles = enclosure(lo, hi, 2, fixed, angles=cos_table(angles))
    for Xlo, Xhi in (plain, with_angles):
        assert (Xlo[4] <= P[0]).all() and (P[0] <= Xhi[4]).all()
    assert ((with_angles[1] - with_angles[0])[4] < 0.6 * (plain[1] - plain[0])[4]).all()


# --- solves --------------------------------------------------------------------------------


def _network(rng, n, q, pairs, width):
    X = rng.uniform(0, 10, size=(n, q))
    D = ((X[:, None] - X[None]) ** 2).sum(-1)
    lo = np.zeros((n, n))
    hi = np.full((n, n), 100.0 ** 2)
    np.fill_diagonal(hi, 0.0)
    m = np.zeros((n, n), bool)
    for i, k in pairs:
        r = math.sqrt(D[i, k])
        lo[i, k] = lo[k, i] = max(r - width, 0.0) ** 2
        hi[i, k] = hi[k, i] = (r + width) ** 2
        m[i, k] = m[k, i] = True
    return X, D, lo, hi, m


@pytest.mark.parametrize("q,seed", [(2, 0), (2, 1), (2, 2), (3, 0), (3, 1)])
def test_a_solve_with_angles_keeps_the_truth(q, seed):
    """End to end: a flexible network (a cycle with a chord) made rigid by angles, signed in
    2-D: the search is complete, the truth lies in a solution box, and every certified
    solution's coordinates meet every angle."""
    rng = np.random.default_rng(seed)
    n = 6 if q == 2 else 5
    pairs = [(i, (i + 1) % n) for i in range(n)] + [(0, 2)]
    if q == 3:
        pairs += [(0, 3), (1, 3), (1, 4)]
    X, D, lo, hi, m = _network(rng, n, q, pairs, 0.02)
    angles = []
    for p, a, b in [(3, 2, 4), (4, 3, 0), (1, 0, 2), (2, 1, 3)][: 3 if q == 2 else 4]:
        t = _angle_at(X, p, a, b, signed=q == 2)
        w = 0.01
        angles.append(Angle(p, (a, b), max(t - w, -7.0 if q == 2 else 0.0),
                            min(t + w, 7.0 if q == 2 else math.pi), signed=q == 2))
    prob = Problem(tuple(f"P{i}" for i in range(n)), q, lo, hi, m, 100.0,
                   angles=tuple(angles), truth=X)
    check_problem(prob)
    r = solve(prob, time_limit=60)
    assert r.status.value == "complete"
    assert any(((D >= s.lower - 1e-9 * D.max()) & (D <= s.upper + 1e-9 * D.max())).all()
               for s in r.solutions)
    table = cos_table(angles)
    for s in r.solutions:
        if s.certified == "feasible":
            Y = s.coordinates
            for (p, a, b), c0, c1 in zip(*table):
                u, v = Y[a] - Y[p], Y[b] - Y[p]
                c = float(u @ v / np.linalg.norm(u) / np.linalg.norm(v))
                assert c0 - 1e-12 <= c <= c1 + 1e-12


def test_nothing_changes_without_angles():
    """A problem without angles or bearings gets no angle contractor and no implied signs."""
    from locsolve.bnp.prepare import prepare
    from locsolve.options import Options

    rng = np.random.default_rng(1)
    _, _, lo, hi, m = _network(rng, 5, 2, [(0, 1), (1, 2), (2, 0), (2, 3), (3, 4), (4, 0),
                                            (1, 3)], 0.02)
    prob = Problem(tuple("ABCDE"), 2, lo, hi, m, 100.0)
    setup = prepare(prob, Options.from_problem(prob))
    assert setup.extra == () and setup.orientations == ()


def _signs_by_scan(n, q, orientations):
    """The plain reference of make_plan's sign placement: every leaf point scanned for each
    sign's face (the loop make_plan ran before its keyed lookup)."""
    from locsolve.bounds.projection import axes_of

    members = np.eye(n, dtype=bool)[None]
    m = n
    for _ in range(q - 1):
        a, b, others = axes_of(m)
        B, A = members.shape[0], len(a)
        child = np.empty((B, A, m - 1, n), dtype=bool)
        child[:, :, 0] = members[:, a] | members[:, b]
        child[:, :, 1:] = members[:, others]
        members = child.reshape(B * A, m - 1, n)
        m -= 1
    B = members.shape[0]
    masks: dict = {}
    single = members.sum(axis=-1) == 1
    for o in orientations:
        face = np.zeros(n, dtype=bool)
        face[list(o.face)] = True
        rows, cols = np.nonzero((members == face).all(axis=-1))
        i, k = o.apexes
        for r, j in zip(rows, cols):
            ii = np.nonzero(members[r, :, i] & single[r])[0]
            kk = np.nonzero(members[r, :, k] & single[r])[0]
            if len(ii) != 1 or len(kk) != 1:
                continue
            if int(j) not in masks:
                masks[int(j)] = (np.zeros((B, m, m), bool), np.zeros((B, m, m), bool))
            mask = masks[int(j)][0 if o.sign > 0 else 1]
            mask[r, ii[0], kk[0]] = mask[r, kk[0], ii[0]] = True
    return masks


@pytest.mark.parametrize("q", [2, 3])
def test_make_plan_places_signs_as_the_scan_does(q):
    from locsolve.bounds.contract import make_plan
    from locsolve.problem import Orientation

    rng = np.random.default_rng(20 + q)
    n = 7
    signs = []
    for _ in range(25):
        pts = [int(v) for v in rng.choice(n, q + 2, replace=False)]
        signs.append(Orientation(tuple(pts[:q]), (pts[q], pts[q + 1]), int(rng.choice([-1, 1]))))
    plan = make_plan(n, q, signs)
    want = _signs_by_scan(n, q, signs)
    assert plan.signs is not None and plan.signs.keys() == want.keys()
    for j in want:
        for got, ref in zip(plan.signs[j], want[j]):
            assert np.array_equal(got, ref)


# --- campaigns: the must-hold ------------------------------------------------------


def _pose_radii(problem, time_limit=120):
    r = solve(problem, time_limit=time_limit)
    assert r.status.value == "complete" and len(r.solutions) == 1
    s = r.solutions[0]
    poses = np.array(sorted(set(range(problem.n)) - set(problem.anchors)))
    E = s.coordinates if s.estimate is None else s.estimate
    err = np.linalg.norm(E - np.asarray(problem.truth), axis=1)[poses]
    radius = np.asarray(s.radius)[poses]
    return radius, err


@pytest.mark.parametrize("seed", [0, 3])
def test_bearings_at_least_halve_every_poses_radius_on_a_campaign(seed):
    """Issue 27, must hold: a room with 12 landmarks as anchors, 2 robots x 6 poses ranging
    (sigma 0.15 m) and taking bearings (sigma 0.005 rad, each pose its own unknown heading):
    with the bearings every pose's uncertainty radius is at most half its radius from the
    ranges alone, and the truth stays within it (measured by scripts/bench_angles.py on
    seeds 0-4: the largest ratio 0.39, the median 0.16-0.24)."""
    from dataclasses import replace

    from locsolve.generate import campaign

    p = campaign(robots=2, poses=6, sigma_min=0.15, sigma_max=0.15, bearings=True, seed=seed)
    r_plain, e_plain = _pose_radii(replace(p, bearings=()))
    r_both, e_both = _pose_radii(p)
    assert (e_plain <= r_plain).all() and (e_both <= r_both).all()
    assert (r_both <= 0.5 * r_plain).all(), r_both / r_plain
    assert np.sqrt((e_both ** 2).mean()) < np.sqrt((e_plain ** 2).mean())


def test_a_pose_ranges_leave_free_is_fixed_by_its_bearings():
    """Issue 27, must hold: a pose that ranges one landmark only can turn about it (a flex of
    the ranges); its bearings of three landmarks make the problem rigid, and the solve is
    complete with the truth inside its radius."""
    from dataclasses import replace

    from locsolve.generate import campaign

    p = campaign(robots=1, poses=3, sigma_min=0.15, sigma_max=0.15, bearings=True, seed=2)
    lone = max(set(range(p.n)) - set(p.anchors))
    marks = [j for j in sorted(p.anchors) if p.measured[lone, j]]
    assert len(marks) >= 3
    lower, upper, measured = p.lower.copy(), p.upper.copy(), p.measured.copy()
    for j in range(p.n):
        if j != lone and j != marks[0] and measured[lone, j]:
            measured[lone, j] = measured[j, lone] = False
            lower[lone, j] = lower[j, lone] = 0.0
            upper[lone, j] = upper[j, lone] = p.unknown_max ** 2
    sights = tuple(b for b in p.bearings if b.pair[0] != lone or b.pair[1] in marks[:3])
    q = replace(p, lower=lower, upper=upper, measured=measured, bearings=sights)
    check_problem(q)
    assert not rigidity(q.measured, 2).rigid
    assert rigidity(q.measured, 2, angles=np.array(
        [(a.at, *a.between) for a in all_angles(q)])).rigid
    radius, err = _pose_radii(q)
    assert (err <= radius).all()


def test_the_result_file_holds_the_angles_the_solver_read(tmp_path):
    import h5py

    from locsolve.io.hdf5 import read_result, write_result

    rng = np.random.default_rng(0)
    n = 6
    pairs = [(i, (i + 1) % n) for i in range(n)] + [(0, 2)]
    X, _, lo, hi, m = _network(rng, n, 2, pairs, 0.02)
    t = _angle_at(X, 3, 2, 4, signed=True)
    heading = 0.3
    b = []
    for j in (2, 4, 5):
        d = X[j] - X[1]
        b.append(Bearing((1, j), math.atan2(d[1], d[0]) - heading, 0.001))
    prob = Problem(tuple(f"P{i}" for i in range(n)), 2, lo, hi, m, 100.0,
                   angles=(Angle(3, (2, 4), t - 0.01, t + 0.01, signed=True),),
                   bearings=tuple(b), truth=X)
    r = solve(prob, time_limit=60)
    path = tmp_path / "r.h5"
    write_result(r, path)
    with h5py.File(path, "r") as f:
        g = f["problem"]
        assert g["angle_points"].shape == (1 + 3, 3)
        assert list(g["angle_from_bearings"][()]) == [False, True, True, True]
        assert g["angle_signed"][()].all()
    back = read_result(path)
    assert back.problem.angles == prob.angles
    # without the source text the problem is rebuilt from the arrays, its own angles too
    with h5py.File(path, "r+") as f:
        del f["problem/source"]
        f["problem"].create_dataset("source", data="")
    assert read_result(path).problem.angles == prob.angles


# --- the review's findings (each failed before its fix) -------------------------------------


def _two_signed_triangles(flip_second: bool):
    """Points A-D ranged pairwise, E ranged by A and B only (its mirror through AB meets every
    range); signed angles at A from B to E and at C from D to A: triangles that share no
    edge, so only their turns taken together rule out E's mirror.  ``flip_second``: every
    pair ranged (E too) and the second angle's sign negated: no configuration."""
    X = np.array([[0., 0.], [4., 0.], [4.5, 3.], [0.5, 3.5], [2., 1.5]])
    n = 5
    D = ((X[:, None] - X[None]) ** 2).sum(-1)
    d = np.sqrt(D)
    lo, hi = np.maximum(d - 0.01, 0) ** 2, (d + 0.01) ** 2
    m = np.zeros((n, n), bool)
    m[:4, :4] = ~np.eye(4, dtype=bool)
    for k in ((0, 1, 2, 3) if flip_second else (0, 1)):
        m[4, k] = m[k, 4] = True
    lo[~m], hi[~m] = 0.0, 100.0 ** 2
    np.fill_diagonal(lo, 0)
    np.fill_diagonal(hi, 0)
    angles = []
    for j, (p, a, b) in enumerate([(0, 1, 4), (2, 3, 0)]):
        t = _angle_at(X, p, a, b, signed=True) * (-1 if flip_second and j == 1 else 1)
        angles.append(Angle(p, (a, b), t - 0.05, t + 0.05, signed=True))
    return X, D, Problem(tuple("ABCDE"), 2, lo, hi, m, 100.0, angles=tuple(angles), truth=X)


def test_signed_angles_whose_triangles_share_no_edge_are_kept_together():
    _, D, p = _two_signed_triangles(False)
    r = solve(p, time_limit=60)
    assert r.status.value == "complete" and len(r.solutions) == 1
    s = r.solutions[0]
    assert ((D >= s.lower - 1e-9) & (D <= s.upper + 1e-9)).all()
    assert s.certified == "feasible"
    for a in p.angles:
        t = _angle_at(s.coordinates, a.at, *a.between, signed=True)
        assert a.lower <= t <= a.upper
    assert not getattr(r, "ambiguities", ())  # E's flip breaks the first angle's turn
    _, _, bad = _two_signed_triangles(True)
    assert solve(bad, time_limit=60).status.value == "infeasible"


def test_exact_collinear_data_with_a_straight_angle_stays_feasible():
    """Exact data from decimal coordinates, A, B, C collinear: the angle of 180 degrees at B
    touches at a single value that rounding puts a few ulps past; the box is not empty."""
    X = np.array([[-906.0, -631.8], [-897.88, -627.0], [1245.8, 640.2], [114.473333, -406.45]])
    D = ((X[:, None] - X[None]) ** 2).sum(-1)
    for lo in (180.0, 170.0):
        angle = Angle(1, (0, 2), math.radians(lo), math.radians(180.0))
        p = Problem(tuple("ABCD"), 2, D.copy(), D.copy(), ~np.eye(4, dtype=bool), 1e5,
                    angles=(angle,), truth=X)
        r = solve(p, time_limit=30)
        assert r.status.value == "complete"
        assert any(((D >= s.lower - 1e-9 * D.max()) & (D <= s.upper + 1e-9 * D.max())).all()
                   for s in r.solutions)


def test_bearings_half_a_turn_apart_decide_no_sign():
    for deg in range(0, 360, 7):
        p = Problem(tuple("RAB"), 2, np.zeros((3, 3)), np.zeros((3, 3)),
                    np.zeros((3, 3), bool), 0.0,
                    bearings=(Bearing((0, 1), math.radians(deg)),
                              Bearing((0, 2), math.radians(deg + 180))))
        assert all(sign(a) == 0 for a in from_bearings(p))


def test_check_problem_refuses_bad_bearings():
    base = dict(labels=("A", "B", "C"), dimension=2, lower=np.zeros((3, 3)),
                upper=np.zeros((3, 3)), measured=np.zeros((3, 3), bool), unknown_max=0.0)
    for bad in (Bearing((0, 1), math.nan), Bearing((0, 1), 0.0, -0.1), Bearing((0, 0), 0.0),
                Bearing((0, 7), 0.0)):
        with pytest.raises(ValueError):
            check_problem(Problem(**base, bearings=(bad,)))


def test_an_angle_that_allows_every_value_does_not_move_the_estimate():
    from locsolve.estimate import _angle_terms

    base = dict(labels=("A", "B", "C"), dimension=2, lower=np.zeros((3, 3)),
                upper=np.zeros((3, 3)), measured=np.zeros((3, 3), bool), unknown_max=0.0)
    for vacuous in (Angle(0, (1, 2), 0.0, math.pi),
                    Angle(0, (1, 2), -math.pi, math.pi, signed=True)):
        assert _angle_terms(Problem(**base, angles=(vacuous,))) is None
