/* The rows and normal equations of a small least-squares fit, compiled
 * (locsolve.levenberg._Fit.rows, .system, .dense and levenberg._damping).
 *
 * One call computes the residuals r of a configuration X (pair rows, the box rows outside the
 * shrunk box, the priors' rows, in _Fit.rows' order) and, asked for, g = J^T r, the diagonal
 * blocks of J^T J, the dense J^T J (nf q, nf q) and Marquardt's scaling D: what numpy makes of
 * tiny arrays in many calls, in one.  Every number is computed with the very IEEE double
 * operations of the numpy code, in the same order (no reassociation, no fused multiply-add:
 * see setup.py): a difference's squared length einsum("pk,pk->p")'s order on this build
 * (d0 d0 + d1 d1; for q = 3 (d0 d0 + d2 d2) + d1 d1, as sampling._squares), np.clip's NaN
 * rules, np.bincount's and np.add.at's sums in input order from zero (each pass of the numpy
 * code its own pass here), so the results are bitwise numpy's
 * (tests/model/test_lm_kernel.py).  The sum r . r (BLAS) and the steps' solves (LAPACK) stay
 * numpy's; so do fits with angle rows and those solved by conjugate gradients.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include "_buffers.h"
#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#define QMAX 3

/* the squared length of d (q values), in einsum("pk,pk->p")'s order */
static inline double squares(const double *d, int q)
{
    if (q == 1)
        return d[0] * d[0];
    if (q == 2)
        return d[0] * d[0] + d[1] * d[1];
    return (d[0] * d[0] + d[2] * d[2]) + d[1] * d[1];
}

/* numpy's clip of one value: min(max(x, lo), hi), a NaN of x or of a bound kept */
static inline double clip(double x, double lo, double hi)
{
    double y = isnan(x) ? x : (x > lo ? x : lo);
    return isnan(y) ? y : (y < hi ? y : hi);
}

static int indices_ok(const int64_t *idx, Py_ssize_t count, int64_t lo, int64_t hi)
{
    for (Py_ssize_t t = 0; t < count; t++)
        if (idx[t] < lo || idx[t] >= hi)
            return 0;
    return 1;
}

enum { X_, IU, JU, VALUE, WEIGHT, VIU, VJU, VAR, PU, PV, BA, BB, PRIOR, AT, PWEIGHT, PVAR, R,
       G, BLOCKS, DIAG, A_, NBUF };

PyDoc_STRVAR(rows_doc,
"rows(X, iu, ju, value, weight, var_iu, var_ju, var, pu, pv, a, b, sub, w, prior, at,\n"
"     prior_weight, prior_var, nf, r, g, blocks, diag, A) -> (m, rows)\n\n"
"_Fit.rows' residuals of X (n, q), q <= 3, into r (at least P + B + K q): the pair rows\n"
"iu, ju (P,) int64 with value, weight (P,) and their variables var_iu, var_ju (-1: fixed);\n"
"the box pairs pu, pv (B,) int64 within [a, b] (B,), those of sub (int64, None: all) outside\n"
"it with weight w (var (n + 1,) int64: each point's variable); the priors prior (K,) int64\n"
"at at (K, q) with prior_weight (K,) and their variables prior_var.  m: the residuals\n"
"written, rows: the pair and box rows among them.  With g (nf, q), blocks (nf, q, q) and\n"
"diag (nf, q) (else None) _Fit.system's g and blocks and _damping's D; with A (nf q, nf q)\n"
"too, _Fit.dense's J^T J.  All float64 / int64 C-contiguous.  Bitwise numpy's.");

static PyObject *py_rows(PyObject *self, PyObject *args)
{
    (void)self;
    PyObject *o[NBUF], *o_sub;
    double wbox;
    long nf_;
    Py_buffer v[NBUF + 1];
    memset(v, 0, sizeof(v));
    if (!PyArg_ParseTuple(args, "OOOOOOOOOOOOOdOOOOlOOOOO", &o[X_], &o[IU], &o[JU], &o[VALUE],
                          &o[WEIGHT], &o[VIU], &o[VJU], &o[VAR], &o[PU], &o[PV], &o[BA],
                          &o[BB], &o_sub, &wbox, &o[PRIOR], &o[AT], &o[PWEIGHT], &o[PVAR],
                          &nf_, &o[R], &o[G], &o[BLOCKS], &o[DIAG], &o[A_]))
        return NULL;
    static const char *names[NBUF] = {"X", "iu", "ju", "value", "weight", "var_iu", "var_ju",
                                      "var", "pu", "pv", "a", "b", "prior", "at",
                                      "prior_weight", "prior_var", "r", "g", "blocks", "diag",
                                      "A"};
    static const int ints[NBUF] = {0, 1, 1, 0, 0, 1, 1, 1, 1, 1, 0, 0, 1, 0, 0, 1,
                                   0, 0, 0, 0, 0};
    int ok = 0;
    double *Gm = NULL, *acc = NULL;
    int64_t *rv = NULL;
    Py_ssize_t m = 0, mrows = 0;
    int jac = o[G] != Py_None;
    for (int t = 0; t < NBUF; t++) {
        if (t >= G && o[t] == Py_None)
            continue;
        if (get_buffer(o[t], &v[t], ints[t] ? "qlLQ" : "d", 8, names[t]) < 0)
            goto done;
    }
    if (o_sub != Py_None && get_buffer(o_sub, &v[NBUF], "qlLQ", 8, "sub") < 0)
        goto done;
    if (v[X_].ndim != 2 || v[X_].shape[1] < 1 || v[X_].shape[1] > QMAX
        || v[X_].shape[0] > INT32_MAX / 4 || nf_ < 0 || nf_ > v[X_].shape[0]) {
        PyErr_SetString(PyExc_ValueError, "rows: X must be (n, q), q in 1..3, nf <= n");
        goto done;
    }
    int n = (int)v[X_].shape[0], q = (int)v[X_].shape[1], nf = (int)nf_;
    Py_ssize_t P = v[IU].len / 8, B = v[PU].len / 8, K = v[PRIOR].len / 8;
    Py_ssize_t S = o_sub == Py_None ? B : v[NBUF].len / 8;
    Py_ssize_t N = (Py_ssize_t)nf * q;
    int dense = jac && o[A_] != Py_None;
    if (v[JU].len != P * 8 || v[VALUE].len != P * 8 || v[WEIGHT].len != P * 8
        || v[VIU].len != P * 8 || v[VJU].len != P * 8 || v[VAR].len != ((Py_ssize_t)n + 1) * 8
        || v[PV].len != B * 8 || v[BA].len != B * 8 || v[BB].len != B * 8
        || v[AT].len != K * q * 8 || v[PWEIGHT].len != K * 8 || v[PVAR].len != K * 8
        || v[R].len < (P + S + K * q) * 8 || v[R].readonly
        || (jac && (o[BLOCKS] == Py_None || o[DIAG] == Py_None))
        || (jac && (v[G].len != N * 8 || v[BLOCKS].len != N * q * 8 || v[DIAG].len != N * 8
                    || v[G].readonly || v[BLOCKS].readonly || v[DIAG].readonly))
        || (dense && (v[A_].len != N * N * 8 || v[A_].readonly))) {
        PyErr_SetString(PyExc_ValueError, "rows: inconsistent shapes (or outputs read-only)");
        goto done;
    }
    const int64_t *iu = v[IU].buf, *ju = v[JU].buf, *viu = v[VIU].buf, *vju = v[VJU].buf;
    const int64_t *var = v[VAR].buf, *pu = v[PU].buf, *pv = v[PV].buf, *prior = v[PRIOR].buf;
    const int64_t *pvar = v[PVAR].buf, *sub = o_sub == Py_None ? NULL : v[NBUF].buf;
    if (!indices_ok(iu, P, 0, n) || !indices_ok(ju, P, 0, n) || !indices_ok(viu, P, -1, nf)
        || !indices_ok(vju, P, -1, nf) || !indices_ok(var, (Py_ssize_t)n + 1, -1, nf)
        || !indices_ok(pu, B, 0, n) || !indices_ok(pv, B, 0, n)
        || (sub && !indices_ok(sub, S, 0, B)) || !indices_ok(prior, K, 0, n)
        || !indices_ok(pvar, K, -1, nf)) {
        PyErr_SetString(PyExc_ValueError, "rows: index out of range");
        goto done;
    }
    const double *X = v[X_].buf, *value = v[VALUE].buf, *weight = v[WEIGHT].buf;
    const double *ba = v[BA].buf, *bb = v[BB].buf, *at = v[AT].buf, *pw = v[PWEIGHT].buf;
    double *r = v[R].buf;
    /* each row's gradient G (q) and the two variables it sits at (nf: none); with jac the
     * sums of g by vi and by vj and the blocks (nf + 1 rows each: nf gathers the fixed) */
    size_t qq = (size_t)q * q;
    Gm = malloc(sizeof(double) * ((size_t)(P + S) * q + 1));
    rv = malloc(sizeof(int64_t) * ((size_t)(P + S) * 2 + 1));
    if (jac)
        acc = malloc(sizeof(double) * ((size_t)(nf + 1) * (2 * q + qq) + 1));
    if (!Gm || !rv || (jac && !acc)) {
        PyErr_NoMemory();
        goto done;
    }
    Py_BEGIN_ALLOW_THREADS
    double d[QMAX];
    /* the pair rows: r = weight (|d| - value), G = weight (d / |d|) (|d| = 0: d / 1) */
    for (Py_ssize_t p = 0; p < P; p++) {
        const double *xi = X + (size_t)iu[p] * q, *xj = X + (size_t)ju[p] * q;
        for (int k = 0; k < q; k++)
            d[k] = xi[k] - xj[k];
        double dist = sqrt(squares(d, q));
        r[m++] = weight[p] * (dist - value[p]);
        if (jac) {
            double den = dist > 0 ? dist : 1.0;
            for (int k = 0; k < q; k++)
                Gm[(size_t)mrows * q + k] = weight[p] * (d[k] / den);
            rv[2 * mrows] = viu[p] < 0 ? nf : viu[p];
            rv[2 * mrows + 1] = vju[p] < 0 ? nf : vju[p];
        }
        mrows++;
    }
    /* the box rows outside [a, b]: w (|e| - clip(|e|, a, b)), G = w (e / |e|) */
    for (Py_ssize_t s = 0; s < S; s++) {
        Py_ssize_t t = sub ? sub[s] : s;
        const double *xi = X + (size_t)pu[t] * q, *xj = X + (size_t)pv[t] * q;
        for (int k = 0; k < q; k++)
            d[k] = xi[k] - xj[k];
        double de = sqrt(squares(d, q));
        double viol = de - clip(de, ba[t], bb[t]);
        if (viol == 0)
            continue;
        r[m++] = wbox * viol;
        if (jac) {
            double den = de > 0 ? de : 1.0;
            for (int k = 0; k < q; k++)
                Gm[(size_t)mrows * q + k] = wbox * (d[k] / den);
            int64_t a = var[pu[t]], b = var[pv[t]];
            rv[2 * mrows] = a < 0 ? nf : a;
            rv[2 * mrows + 1] = b < 0 ? nf : b;
        }
        mrows++;
    }
    /* the priors: prior_weight (x - at) */
    for (Py_ssize_t k = 0; k < K; k++)
        for (int c = 0; c < q; c++)
            r[m++] = pw[k] * (X[(size_t)prior[k] * q + c] - at[(size_t)k * q + c]);
    if (jac) {
        double *g = v[G].buf, *blocks = v[BLOCKS].buf, *diag = v[DIAG].buf;
        /* g: bincount over vi of G r minus bincount over vj, then np.add.at of the priors */
        double *S1 = acc, *S2 = acc + (size_t)(nf + 1) * q, *bl = acc + (size_t)(nf + 1) * 2 * q;
        memset(acc, 0, sizeof(double) * (size_t)(nf + 1) * (2 * q + qq));
        for (Py_ssize_t p = 0; p < mrows; p++)
            for (int k = 0; k < q; k++) {
                double t = Gm[(size_t)p * q + k] * r[p];
                S1[(size_t)rv[2 * p] * q + k] += t;
                S2[(size_t)rv[2 * p + 1] * q + k] += t;
            }
        for (Py_ssize_t t = 0; t < (Py_ssize_t)(nf + 1) * q; t++)
            S1[t] = S1[t] - S2[t];
        for (Py_ssize_t k = 0; k < K; k++) {
            int64_t x = pvar[k] < 0 ? nf : pvar[k];
            for (int c = 0; c < q; c++)
                S1[(size_t)x * q + c] += pw[k] * r[mrows + k * q + c];
        }
        memcpy(g, S1, sizeof(double) * (size_t)nf * q);
        /* blocks: np.add.at over vi of G G^T, then over vj, then the priors' w^2 I */
        for (int side = 0; side < 2; side++)
            for (Py_ssize_t p = 0; p < mrows; p++) {
                const double *Gp = Gm + (size_t)p * q;
                double *o = bl + (size_t)rv[2 * p + side] * qq;
                for (int k = 0; k < q; k++)
                    for (int l = 0; l < q; l++)
                        o[k * q + l] += Gp[k] * Gp[l];
            }
        for (Py_ssize_t k = 0; k < K; k++) {
            int64_t x = pvar[k] < 0 ? nf : pvar[k];
            double w2 = pw[k] * pw[k];
            for (int a = 0; a < q; a++)
                for (int b = 0; b < q; b++)
                    bl[(size_t)x * qq + a * q + b] += w2 * (a == b ? 1.0 : 0.0);
        }
        memcpy(blocks, bl, sizeof(double) * (size_t)nf * qq);
        /* _damping: the diagonal, floored at 1e-12 max(its largest (0 at least), tiny) */
        double top = 0.0;
        for (Py_ssize_t t = 0; t < N; t++) {
            double x = blocks[(size_t)(t / q) * qq + (t % q) * (q + 1)];
            diag[t] = x;
            top = (top >= x || isnan(top)) ? top : x;
        }
        double floor_ = 1e-12 * (DBL_MIN > top ? DBL_MIN : top);
        for (Py_ssize_t t = 0; t < N; t++)
            diag[t] = (diag[t] >= floor_ || isnan(diag[t])) ? diag[t] : floor_;
        if (dense) {
            /* _Fit.dense: bincount of -(G G^T) at (vi, vj) of the rows between two variables,
             * then of the transposes at (vj, vi), then the diagonal blocks added */
            double *A = v[A_].buf;
            memset(A, 0, sizeof(double) * (size_t)N * N);
            for (int side = 0; side < 2; side++)
                for (Py_ssize_t p = 0; p < mrows; p++) {
                    int64_t a = rv[2 * p], b = rv[2 * p + 1];
                    if (a >= nf || b >= nf)
                        continue;
                    if (side) {
                        a = b;
                        b = rv[2 * p];
                    }
                    const double *Gp = Gm + (size_t)p * q;
                    for (int k = 0; k < q; k++)
                        for (int l = 0; l < q; l++)
                            A[(size_t)(a * q + k) * N + b * q + l] += -(Gp[k] * Gp[l]);
                }
            for (int f = 0; f < nf; f++)
                for (int k = 0; k < q; k++)
                    for (int l = 0; l < q; l++)
                        A[(size_t)(f * q + k) * N + f * q + l] += blocks[(size_t)f * qq + k * q + l];
        }
    }
    Py_END_ALLOW_THREADS
    ok = 1;
done:
    free(Gm);
    free(rv);
    free(acc);
    release(v, NBUF + 1);
    if (!ok)
        return NULL;
    return Py_BuildValue("nn", m, mrows);
}


/* ---- levenberg._reseat: the trilaterations of each point and the best of them ---------- */

/* numpy's pairwise sum of n doubles (add.reduce over a contiguous axis), from 0 */
static double pairwise(const double *a, Py_ssize_t n)
{
    if (n < 8) {
        double res = 0.;
        for (Py_ssize_t i = 0; i < n; i++)
            res += a[i];
        return res;
    }
    if (n <= 128) {
        double r[8];
        Py_ssize_t i;
        for (int j = 0; j < 8; j++)
            r[j] = a[j];
        for (i = 8; i < n - (n % 8); i += 8)
            for (int j = 0; j < 8; j++)
                r[j] += a[i + j];
        double res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));
        for (; i < n; i++)
            res += a[i];
        return res;
    }
    Py_ssize_t n2 = n / 2;
    n2 -= n2 % 8;
    return pairwise(a, n2) + pairwise(a + n2, n - n2);
}

/* np.maximum(x, 0.0): NaN kept */
static inline double max0(double x) { return (x >= 0.0 || x != x) ? x : 0.0; }

/* levenberg._point_costs of one point placed at y: its K rows' cost, the others at X */
static double point_cost(const double *X, int q, const int64_t *nb, const double *nv,
                         const double *nw, Py_ssize_t K, const double *y, double *t)
{
    for (Py_ssize_t k = 0; k < K; k++) {
        const double *o = X + (size_t)(nb[k] > 0 ? nb[k] : 0) * q;
        double s = 0.;
        for (int j = 0; j < q; j++) {
            double e = y[j] - o[j];
            s += e * e;
        }
        double r = nw[k] * (sqrt(s) - nv[k]);
        t[k] = r * r;
    }
    return pairwise(t, K);
}

/* levenberg._trilaterations of one point, choice (a, b[, c]) of its neighbours: the two
 * candidates (plus, minus) into out (2 q), NaN where bad */
static void trilaterate(const double *X, int q, const int64_t *nb, const double *nv,
                        const int *ch, double *plus, double *minus)
{
    const double *c0 = X + (size_t)(nb[ch[0]] > 0 ? nb[ch[0]] : 0) * q;
    const double *c1 = X + (size_t)(nb[ch[1]] > 0 ? nb[ch[1]] : 0) * q;
    double r0 = nv[ch[0]], r1 = nv[ch[1]];
    int bad = nb[ch[0]] < 0 || nb[ch[1]] < 0;
    double e1[3], e2[3], base[3], h;
    double d = 0.;
    for (int k = 0; k < q; k++) {
        e1[k] = c1[k] - c0[k];
        d += e1[k] * e1[k];
    }
    d = sqrt(d);
    for (int k = 0; k < q; k++)
        e1[k] = e1[k] / d;
    double x = ((r0 * r0 - r1 * r1) + d * d) / (2.0 * d);
    if (q == 2) {
        e2[0] = -e1[1];
        e2[1] = e1[0];
        h = sqrt(max0(r0 * r0 - x * x));
        for (int k = 0; k < 2; k++)
            base[k] = c0[k] + x * e1[k];
    } else {
        const double *c2 = X + (size_t)(nb[ch[2]] > 0 ? nb[ch[2]] : 0) * q;
        double r2 = nv[ch[2]];
        bad |= nb[ch[2]] < 0;
        double v[3], w[3];
        for (int k = 0; k < 3; k++)
            v[k] = c2[k] - c0[k];
        double i = (e1[0] * v[0] + e1[2] * v[2]) + e1[1] * v[1]; /* einsum's order */
        double j = 0.;
        for (int k = 0; k < 3; k++) {
            w[k] = v[k] - i * e1[k];
            j += w[k] * w[k];
        }
        j = sqrt(j);
        for (int k = 0; k < 3; k++)
            w[k] = w[k] / j;
        double y = (((r0 * r0 - r2 * r2) + i * i) + j * j) / (2.0 * j) - i * x / j;
        h = sqrt(max0((r0 * r0 - x * x) - y * y));
        for (int k = 0; k < 3; k++)
            base[k] = (c0[k] + x * e1[k]) + y * w[k];
        e2[0] = e1[1] * w[2] - e1[2] * w[1];
        e2[1] = e1[2] * w[0] - e1[0] * w[2];
        e2[2] = e1[0] * w[1] - e1[1] * w[0];
    }
    int fp = !bad, fm = !bad;
    for (int k = 0; k < q; k++) {
        plus[k] = base[k] + h * e2[k];
        minus[k] = base[k] - h * e2[k];
        fp &= isfinite(plus[k]) != 0;
        fm &= isfinite(minus[k]) != 0;
    }
    for (int k = 0; k < q; k++) {
        if (!fp)
            plus[k] = NAN;
        if (!fm)
            minus[k] = NAN;
    }
}

PyDoc_STRVAR(reseat_doc,
"reseat(X, nb, nv, nw, rows, m, Y) -> moved\n\n"
"levenberg._reseat's moves: for each point rows[r] (its neighbour tables nb (R, K) int64,\n"
"nv, nw (R, K)), the candidates of levenberg._trilaterations from its m most precise\n"
"neighbours (m >= q, q in 2..3) and levenberg._point_costs of them and of X's place; a\n"
"point moves to its best where that gains more than 1.  Y (n, q) is X with the moves;\n"
"returns how many moved.  Bitwise numpy's.");

static PyObject *py_reseat(PyObject *self, PyObject *args)
{
    (void)self;
    PyObject *o[6], *o_Y;
    int m;
    Py_buffer v[7];
    memset(v, 0, sizeof(v));
    if (!PyArg_ParseTuple(args, "OOOOOiO", &o[0], &o[1], &o[2], &o[3], &o[4], &m, &o_Y))
        return NULL;
    static const char *names[6] = {"X", "nb", "nv", "nw", "rows", "Y"};
    static const int ints[6] = {0, 1, 0, 0, 1, 0};
    o[5] = o_Y;
    int ok = 0;
    Py_ssize_t moved = 0;
    int *choice = NULL;
    double *t = NULL, *cand = NULL;
    for (int a = 0; a < 6; a++)
        if (get_buffer(o[a], &v[a], ints[a] ? "qlLQ" : "d", 8, names[a]) < 0)
            goto done;
    if (v[0].ndim != 2 || v[0].shape[1] < 2 || v[0].shape[1] > 3 || v[1].ndim != 2) {
        PyErr_SetString(PyExc_ValueError, "reseat: X must be (n, q), q in 2..3; nb (R, K)");
        goto done;
    }
    Py_ssize_t n = v[0].shape[0], R = v[1].shape[0], K = v[1].shape[1];
    int q = (int)v[0].shape[1];
    if (v[2].len != R * K * 8 || v[3].len != R * K * 8 || v[4].len != R * 8
        || v[5].len != n * q * 8 || v[5].readonly || m < q || m > K || m > 30
        || !indices_ok(v[1].buf, R * K, -1, n) || !indices_ok(v[4].buf, R, 0, n)) {
        PyErr_SetString(PyExc_ValueError, "reseat: inconsistent shapes or indices");
        goto done;
    }
    /* the choices of q among m, in itertools.combinations' order */
    int P = 0, idx[3];
    for (int k = 0; k < q; k++)
        idx[k] = k;
    choice = malloc(sizeof(int) * 3 * 4096);
    t = malloc(sizeof(double) * ((size_t)K + 1));
    if (!choice || !t) {
        PyErr_NoMemory();
        goto done;
    }
    for (;;) {
        if (P >= 4096) {
            PyErr_SetString(PyExc_ValueError, "reseat: too many choices");
            goto done;
        }
        for (int k = 0; k < q; k++)
            choice[P * q + k] = idx[k];
        P++;
        int k = q - 1;
        while (k >= 0 && idx[k] == m - q + k)
            k--;
        if (k < 0)
            break;
        idx[k]++;
        for (int l = k + 1; l < q; l++)
            idx[l] = idx[l - 1] + 1;
    }
    cand = malloc(sizeof(double) * (size_t)(2 * P) * q);
    if (!cand) {
        PyErr_NoMemory();
        goto done;
    }
    const double *X = v[0].buf, *NV = v[2].buf, *NW = v[3].buf;
    const int64_t *NB = v[1].buf, *rows = v[4].buf;
    double *Y = v[5].buf;
    Py_BEGIN_ALLOW_THREADS
    memcpy(Y, X, sizeof(double) * (size_t)n * q);
    for (Py_ssize_t r = 0; r < R; r++) {
        const int64_t *nb = NB + (size_t)r * K;
        const double *nv = NV + (size_t)r * K, *nw = NW + (size_t)r * K;
        for (int p = 0; p < P; p++)
            trilaterate(X, q, nb, nv, choice + p * q, cand + (size_t)p * q,
                        cand + (size_t)(P + p) * q);
        double here = point_cost(X, q, nb, nv, nw, K, X + (size_t)rows[r] * q, t);
        /* np.argmin over the candidates' costs (inf where NaN candidates): the first least,
         * or the first NaN cost */
        int best = -1;
        double low = 0.;
        for (int c = 0; c < 2 * P; c++) {
            const double *y = cand + (size_t)c * q;
            double cost = y[0] != y[0] ? INFINITY : point_cost(X, q, nb, nv, nw, K, y, t);
            if (cost != cost) {
                best = c;
                low = cost;
                break;
            }
            if (best < 0 || cost < low) {
                best = c;
                low = cost;
            }
        }
        if (best >= 0 && here - low > 1.0) {
            memcpy(Y + (size_t)rows[r] * q, cand + (size_t)best * q, sizeof(double) * q);
            moved++;
        }
    }
    Py_END_ALLOW_THREADS
    ok = 1;
done:
    free(choice);
    free(t);
    free(cand);
    release(v, 6);
    if (!ok)
        return NULL;
    return PyLong_FromSsize_t(moved);
}

static PyMethodDef methods[] = {
    {"rows", py_rows, METH_VARARGS, rows_doc},
    {"reseat", py_reseat, METH_VARARGS, reseat_doc},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "_lm",
    "Compiled rows and normal equations of small fits (see locsolve.levenberg).", -1, methods,
};

PyMODINIT_FUNC PyInit__lm(void) { return PyModule_Create(&module); }
