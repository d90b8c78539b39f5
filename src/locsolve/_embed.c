/* Small kernels of a solution's finish.  The normal equations of embed.refine's Gauss-Newton
 * step (see locsolve.embed): the pair rows' residuals and J^T J, J^T r summed pair by pair in
 * np.add.at's order; and the signed last coordinate of bounds.newton.coordinate_box
 * (_last_axis: y_sides, signed_y, widen).  Bitwise the numpy code's (no FMA: setup.py's
 * flags). */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include "_buffers.h"

#define QMAX 3

static int indices_ok(const int64_t *idx, Py_ssize_t count, int64_t lo, int64_t hi)
{
    for (Py_ssize_t t = 0; t < count; t++)
        if (idx[t] < lo || idx[t] >= hi)
            return 0;
    return 1;
}

PyDoc_STRVAR(normal_doc,
"normal(X, iu, ju, w, target, H, nb, order) -> bool\n\n"
"One step's system of embed.refine: with d = X[iu] - X[ju] and r = w (|d|^2 - target)\n"
"(|d|^2 summed as numpy's einsum sums it: order 0 (d0^2 + d1^2) + d2^2, 1 (d0^2 + d2^2) + d1^2)\n"
"(X (n, q) q in 1..3; iu, ju (P,) int64; w, target (P,)), False when r is not all finite\n"
"(H, nb untouched); else H (nq, nq) and nb (nq,) are written with embed.normal_equations'\n"
"J^T J and -J^T r of g = 2 d w, and True.  float64 / int64 C-contiguous.  Bitwise numpy's.");

static PyObject *py_normal(PyObject *self, PyObject *args)
{
    (void)self;
    PyObject *o[7];
    int order;
    Py_buffer v[7];
    memset(v, 0, sizeof(v));
    if (!PyArg_ParseTuple(args, "OOOOOOOi", &o[0], &o[1], &o[2], &o[3], &o[4], &o[5], &o[6],
                          &order))
        return NULL;
    static const char *names[7] = {"X", "iu", "ju", "w", "target", "H", "nb"};
    static const int ints[7] = {0, 1, 1, 0, 0, 0, 0};
    int ok = 0, finite = 1;
    double *g = NULL, *r = NULL;
    for (int a = 0; a < 7; a++)
        if (get_buffer(o[a], &v[a], ints[a] ? "qlLQ" : "d", 8, names[a]) < 0)
            goto done;
    if (v[0].ndim != 2 || v[0].shape[1] < 1 || v[0].shape[1] > QMAX || order < 0 || order > 1) {
        PyErr_SetString(PyExc_ValueError, "normal: X must be (n, q), q in 1..3");
        goto done;
    }
    Py_ssize_t n = v[0].shape[0], q = v[0].shape[1], P = v[1].len / 8, N = n * q;
    if (v[2].len != P * 8 || v[3].len != P * 8 || v[4].len != P * 8 || v[5].len != N * N * 8
        || v[6].len != N * 8 || v[5].readonly || v[6].readonly) {
        PyErr_SetString(PyExc_ValueError, "normal: inconsistent shapes (or outputs read-only)");
        goto done;
    }
    const int64_t *iu = v[1].buf, *ju = v[2].buf;
    if (!indices_ok(iu, P, 0, n) || !indices_ok(ju, P, 0, n)) {
        PyErr_SetString(PyExc_ValueError, "normal: index out of range");
        goto done;
    }
    g = malloc(sizeof(double) * ((size_t)P * q + 1));
    r = malloc(sizeof(double) * ((size_t)P + 1));
    if (!g || !r) {
        PyErr_NoMemory();
        goto done;
    }
    const double *X = v[0].buf, *w = v[3].buf, *target = v[4].buf;
    double *H = v[5].buf, *nb = v[6].buf;
    Py_BEGIN_ALLOW_THREADS
    /* diff = X[iu] - X[ju]; r = w * (einsum(diff, diff) - target); g = 2.0 * diff * w */
    for (Py_ssize_t p = 0; p < P && finite; p++) {
        const double *xi = X + iu[p] * q, *xj = X + ju[p] * q;
        double d[QMAX], s = 0.0;
        for (Py_ssize_t k = 0; k < q; k++)
            d[k] = xi[k] - xj[k];
        if (q == 3 && order == 1)
            s = (d[0] * d[0] + d[2] * d[2]) + d[1] * d[1];
        else
            for (Py_ssize_t k = 0; k < q; k++)
                s += d[k] * d[k];
        r[p] = w[p] * (s - target[p]);
        if (!isfinite(r[p]))
            finite = 0;
        for (Py_ssize_t k = 0; k < q; k++)
            g[p * q + k] = 2.0 * d[k] * w[p];
    }
    if (finite) {
        /* H (n, n, q, q) of np.add.at's four calls in turn, each pair by pair, laid out as
         * H.transpose(0, 2, 1, 3): element (i, j, a, b) at (i q + a) N + j q + b */
        memset(H, 0, sizeof(double) * (size_t)N * N);
        memset(nb, 0, sizeof(double) * (size_t)N);
        for (int call = 0; call < 4; call++) {
            for (Py_ssize_t p = 0; p < P; p++) {
                Py_ssize_t i = (call == 0 || call == 2) ? iu[p] : ju[p];
                Py_ssize_t j = (call == 0 || call == 3) ? iu[p] : ju[p];
                const double *gp = g + p * q;
                for (Py_ssize_t a = 0; a < q; a++)
                    for (Py_ssize_t b = 0; b < q; b++) {
                        double outer = gp[a] * gp[b];
                        double *h = H + (i * q + a) * N + j * q + b;
                        if (call < 2)
                            *h += outer;
                        else
                            *h += -outer;
                    }
            }
        }
        /* b: add.at(b, iu, g r) then add.at(b, ju, -g r); nb = -b */
        for (int call = 0; call < 2; call++)
            for (Py_ssize_t p = 0; p < P; p++) {
                Py_ssize_t i = call == 0 ? iu[p] : ju[p];
                for (Py_ssize_t a = 0; a < q; a++) {
                    double gr = g[p * q + a] * r[p];
                    nb[i * q + a] += call == 0 ? gr : -gr;
                }
            }
        for (Py_ssize_t t = 0; t < N; t++)
            nb[t] = -nb[t];
    }
    Py_END_ALLOW_THREADS
    ok = 1;
done:
    free(g);
    free(r);
    release(v, 7);
    if (!ok)
        return NULL;
    return PyBool_FromLong(finite);
}

PyDoc_STRVAR(signed_axis_doc,
"signed_axis(a_lo, a_hi, s_lo, s_hi, r, slack, rel, atol, y_lo, y_hi)\n\n"
"bounds.newton._last_axis's signed coordinates: with |y| in [a_lo, a_hi] (m,), the reference\n"
"r on the + side and s the projected squared distances to it (m,), y_sides and signed_y of\n"
"them (same[r] True, opposite[r] False), widened by interval.widen(rel, atol), into y_lo,\n"
"y_hi (m,).  float64 C-contiguous.  Bitwise numpy's.");

static inline double max_nan(double x, double y) { return x != x ? x : (y != y ? y : (x >= y ? x : y)); }
static inline double min_nan(double x, double y) { return x != x ? x : (y != y ? y : (x <= y ? x : y)); }

static PyObject *py_signed_axis(PyObject *self, PyObject *args)
{
    (void)self;
    PyObject *o[6];
    Py_ssize_t r;
    double slack, rel, atol;
    Py_buffer v[6];
    memset(v, 0, sizeof(v));
    if (!PyArg_ParseTuple(args, "OOOOndddOO", &o[0], &o[1], &o[2], &o[3], &r, &slack, &rel,
                          &atol, &o[4], &o[5]))
        return NULL;
    static const char *names[6] = {"a_lo", "a_hi", "s_lo", "s_hi", "y_lo", "y_hi"};
    int ok = 0;
    for (int a = 0; a < 6; a++)
        if (get_buffer(o[a], &v[a], "d", 8, names[a]) < 0)
            goto done;
    Py_ssize_t m = v[0].len / 8;
    if (v[1].len != m * 8 || v[2].len != m * 8 || v[3].len != m * 8 || v[4].len != m * 8
        || v[5].len != m * 8 || v[4].readonly || v[5].readonly || r < 0 || r >= m) {
        PyErr_SetString(PyExc_ValueError, "signed_axis: inconsistent shapes or reference");
        goto done;
    }
    const double *alo = v[0].buf, *ahi = v[1].buf, *slo = v[2].buf, *shi = v[3].buf;
    double *ylo = v[4].buf, *yhi = v[5].buf;
    const double ref_lo = alo[r], ref_hi = ahi[r];
    for (Py_ssize_t i = 0; i < m; i++) {
        /* y_sides: square_iv(a_lo - ref_hi, a_hi - ref_lo); (a + ref)**2; crossed */
        double l = alo[i] - ref_hi, h = ahi[i] - ref_lo;
        double A = l * l, B = h * h;
        double same_hi = max_nan(A, B);
        double same_lo = (l <= 0.0 && h >= 0.0) ? 0.0 : min_nan(A, B);
        double ol = alo[i] + ref_lo, oh = ahi[i] + ref_hi;
        double opp_lo = ol * ol, opp_hi = oh * oh;
        int same = !((same_lo > shi[i] + slack) || (slo[i] > same_hi + slack));
        int opposite = !((opp_lo > shi[i] + slack) || (slo[i] > opp_hi + slack));
        if (i == r) {
            same = 1;
            opposite = 0;
        }
        /* signed_y, then widen */
        double lo = (same && !opposite) ? alo[i] : -ahi[i];
        double hi = (opposite && !same) ? -alo[i] : ahi[i];
        ylo[i] = lo - (rel * fabs(lo) + atol);
        yhi[i] = hi + (rel * fabs(hi) + atol);
    }
    ok = 1;
done:
    release(v, 6);
    if (!ok)
        return NULL;
    Py_RETURN_NONE;
}

static PyMethodDef methods[] = {
    {"normal", py_normal, METH_VARARGS, normal_doc},
    {"signed_axis", py_signed_axis, METH_VARARGS, signed_axis_doc},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "_embed",
    "Compiled normal equations of embed.refine and the signed axis of bounds.newton.", -1, methods,
};

PyMODINIT_FUNC PyInit__embed(void) { return PyModule_Create(&module); }
