/* The inner loops of the uncertainty enclosure, compiled (locsolve.uncertainty).
 *
 * uncertainty.sweep_numpy (HC4-revise of every pair, _revise) and uncertainty.cell_sweep_numpy
 * (each point's box cut into grid^q cells, _cell_edges, _cell_distances, _hull_of_cells)
 * written as loops over one point, one pair and one axis at a time.  Every bound is computed
 * with the very IEEE double operations of the numpy code, in the same order (no reassociation,
 * no fused multiply-add: see setup.py), outward rounding by nextafter as np.nextafter does,
 * min/max as np.minimum/np.maximum (a NaN operand wins; of two equal operands the second) and
 * the reductions in numpy's order (the pairs of a point one after the other), so the results
 * are bitwise those of the numpy path (tests/model/test_enclose_kernel.py checks it).  Read the
 * numpy code for the mathematics; the comments here only say which numpy line a loop mirrors.
 *
 * What it saves is numpy's per-call overhead on tiny arrays: a 9-point 2-D problem makes ~600
 * ufunc calls an enclosure.  The angles' cells (uncertainty.angle_cells) stay in numpy; their
 * mask is passed in.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include "_buffers.h"
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#define INLINE static inline __attribute__((always_inline))

/* np.maximum / np.minimum: a NaN operand wins, of two equal ones the second */
INLINE double mx(double a, double b) { return (a > b || a != a) ? a : b; }
INLINE double mn(double a, double b) { return (a < b || a != a) ? a : b; }

/* interval.down / interval.up: nextafter(x, -inf) and nextafter(x, inf), written out on the
 * bits (the float next to x is the integer next to its bits, magnitude and sign apart): the
 * same numbers as the libm call numpy makes (tests/model/test_enclose_kernel.py), inlined --
 * the call was most of a cell sweep's time */
INLINE double bits_step(double x, int64_t step)
{
    uint64_t u;
    memcpy(&u, &x, sizeof(u));
    u += (uint64_t)step;
    memcpy(&x, &u, sizeof(x));
    return x;
}

INLINE double dn(double x)
{
    if (x != x || x == -INFINITY)
        return x;
    if (x == 0.0)
        return -0x1p-1074;
    return bits_step(x, x > 0 ? -1 : 1);
}

INLINE double up(double x)
{
    if (x != x || x == INFINITY)
        return x;
    if (x == 0.0)
        return 0x1p-1074;
    return bits_step(x, x > 0 ? 1 : -1);
}

/* the forward step of _revise and _cell_distances for one axis: d = a - b in [dlo, dhi],
 * its square's bounds [near, far] */
INLINE void square_of(double dlo, double dhi, double *near, double *far)
{
    double lo2 = dlo * dlo, hi2 = dhi * dhi;
    double s = dlo > 0 ? lo2 : (dhi < 0 ? hi2 : 0.0);
    *near = mx(dn(s), 0.0);
    *far = up(mx(lo2, hi2));
}

#define QMAX 3

/* _revise for one pair: the new box (nlo, nhi) of a in [alo, ahi] against b in [blo, bhi] */
static void revise(int q, const double *alo, const double *ahi, const double *blo,
                   const double *bhi, double L, double U, double *nlo, double *nhi)
{
    double dlo[QMAX], dhi[QMAX], slo[QMAX], shi[QMAX];
    for (int m = 0; m < q; m++) {
        dlo[m] = dn(alo[m] - bhi[m]);
        dhi[m] = up(ahi[m] - blo[m]);
        square_of(dlo[m], dhi[m], &slo[m], &shi[m]);
    }
    for (int k = 0; k < q; k++) {
        double rest_lo = 0.0, rest_hi = 0.0;
        for (int m = 0; m < q; m++)
            if (m != k) {
                rest_lo = dn(rest_lo + slo[m]);
                rest_hi = up(rest_hi + shi[m]);
            }
        double s_lo = mx(slo[k], dn(L - rest_hi));
        double s_hi = mn(shi[k], up(U - rest_lo));
        double r_lo = mx(dn(sqrt(mx(s_lo, 0.0))), 0.0);
        double r_hi = up(sqrt(mx(s_hi, 0.0)));
        double plo = mx(dlo[k], r_lo), phi = mn(dhi[k], r_hi);
        double mlo = mx(dlo[k], -r_hi), mhi = mn(dhi[k], -r_lo);
        int pe = plo > phi, me = mlo > mhi;
        double lo = me ? plo : (pe ? mlo : mn(plo, mlo));
        double hi = me ? phi : (pe ? mhi : mx(phi, mhi));
        if ((pe && me) || s_lo > s_hi) {
            lo = dlo[k];
            hi = dhi[k];
        }
        nlo[k] = dn(blo[k] + lo);
        nhi[k] = up(bhi[k] + hi);
    }
}

/* sweep_numpy: out = X intersected with, per point i, max / min over j of the revise of
 * (i, j), the diagonal -inf / inf, reduced over j in order */
static void do_sweep(int n, int q, const double *Xlo, const double *Xhi, const double *lower,
                     const double *upper, double *olo, double *ohi)
{
    double nlo[QMAX], nhi[QMAX], acc_lo[QMAX], acc_hi[QMAX];
    for (int i = 0; i < n; i++) {
        const double *alo = Xlo + (size_t)i * q, *ahi = Xhi + (size_t)i * q;
        for (int j = 0; j < n; j++) {
            if (j == i) {
                for (int k = 0; k < q; k++) {
                    nlo[k] = -INFINITY;
                    nhi[k] = INFINITY;
                }
            } else {
                revise(q, alo, ahi, Xlo + (size_t)j * q, Xhi + (size_t)j * q,
                       lower[(size_t)i * n + j], upper[(size_t)i * n + j], nlo, nhi);
            }
            for (int k = 0; k < q; k++) {
                acc_lo[k] = j == 0 ? nlo[k] : mx(acc_lo[k], nlo[k]);
                acc_hi[k] = j == 0 ? nhi[k] : mn(acc_hi[k], nhi[k]);
            }
        }
        for (int k = 0; k < q; k++) {
            olo[(size_t)i * q + k] = mx(alo[k], acc_lo[k]);
            ohi[(size_t)i * q + k] = mn(ahi[k], acc_hi[k]);
        }
    }
}

/* _cell_edges of one point: edges (q, grid + 1) */
static void cell_edges(int q, int grid, const double *xlo, const double *xhi, double *edges)
{
    for (int k = 0; k < q; k++) {
        double *e = edges + (size_t)k * (grid + 1);
        double w = xhi[k] - xlo[k];
        for (int g = 0; g <= grid; g++) {
            double frac = (double)g / (double)grid;
            e[g] = mn(mx(xlo[k] + w * frac, xlo[k]), xhi[k]);
        }
        e[0] = xlo[k];
        e[grid] = xhi[k];
    }
}

typedef struct {
    int n, q, K, grid, cells;
    const double *Xlo, *Xhi, *lower, *upper;
    const int64_t *table;
    const uint8_t *mask; /* (n, cells) or NULL */
    double *olo, *ohi;
    /* scratch */
    double *edges;      /* q x (grid + 1) */
    double *near, *far; /* q x grid */
    double *slo, *shi;  /* cells */
    uint8_t *ok;        /* cells */
    uint8_t *held;      /* q x grid */
} Cells;

/* cell_sweep_numpy for one point i */
static void cell_point(Cells *S, int i)
{
    const int q = S->q, G = S->grid, C = S->cells, n = S->n;
    const double *xlo = S->Xlo + (size_t)i * q, *xhi = S->Xhi + (size_t)i * q;
    cell_edges(q, G, xlo, xhi, S->edges);
    if (S->mask)
        memcpy(S->ok, S->mask + (size_t)i * C, (size_t)C);
    else
        memset(S->ok, 1, (size_t)C);
    for (int t = 0; t < S->K; t++) {
        int64_t j = S->table[(size_t)i * S->K + t];
        int pad = j < 0;
        int64_t jc = pad ? 0 : j;
        const double *blo = S->Xlo + (size_t)jc * q, *bhi = S->Xhi + (size_t)jc * q;
        double L = pad ? 0.0 : S->lower[(size_t)i * n + jc];
        double U = pad ? INFINITY : S->upper[(size_t)i * n + jc];
        /* _cell_distances: per axis on the grid's indices */
        for (int k = 0; k < q; k++) {
            const double *e = S->edges + (size_t)k * (G + 1);
            for (int g = 0; g < G; g++) {
                double dlo = dn(e[g] - bhi[k]);
                double dhi = up(e[g + 1] - blo[k]);
                square_of(dlo, dhi, &S->near[k * G + g], &S->far[k * G + g]);
            }
        }
        /* summed over the axes, the terms of each cell in the order of the axes; the cells
         * the first axis slowest */
        if (q == 1) {
            for (int c = 0; c < C; c++)
                S->ok[c] &= (S->near[c] <= U) & (S->far[c] >= L);
        } else if (q == 2) {
            for (int g0 = 0, c = 0; g0 < G; g0++)
                for (int g1 = 0; g1 < G; g1++, c++) {
                    double s_lo = dn(S->near[g0] + S->near[G + g1]);
                    double s_hi = up(S->far[g0] + S->far[G + g1]);
                    S->ok[c] &= (s_lo <= U) & (s_hi >= L);
                }
        } else {
            for (int g0 = 0, c = 0; g0 < G; g0++)
                for (int g1 = 0; g1 < G; g1++) {
                    double a_lo = dn(S->near[g0] + S->near[G + g1]);
                    double a_hi = up(S->far[g0] + S->far[G + g1]);
                    for (int g2 = 0; g2 < G; g2++, c++) {
                        double s_lo = dn(a_lo + S->near[2 * G + g2]);
                        double s_hi = up(a_hi + S->far[2 * G + g2]);
                        S->ok[c] &= (s_lo <= U) & (s_hi >= L);
                    }
                }
        }
    }
    double *olo = S->olo + (size_t)i * q, *ohi = S->ohi + (size_t)i * q;
    int some = 0;
    for (int c = 0; c < C; c++)
        some |= S->ok[c];
    if (!some) { /* no configuration: the box is kept */
        for (int k = 0; k < q; k++) {
            olo[k] = xlo[k];
            ohi[k] = xhi[k];
        }
        return;
    }
    /* _hull_of_cells: the k-th indices some cell left holds (held, q x grid), the least and
     * largest of their edges (inf / -inf for the others), reduced in order */
    uint8_t *held = S->held;
    memset(held, 0, (size_t)q * G);
    for (int c = 0; c < C; c++)
        if (S->ok[c])
            for (int k = q - 1, r = c; k >= 0; k--, r /= G)
                held[k * G + r % G] = 1;
    for (int k = 0; k < q; k++) {
        const double *e = S->edges + (size_t)k * (G + 1);
        double lo = 0.0, hi = 0.0;
        for (int g = 0; g < G; g++) {
            int h = held[k * G + g];
            double a = h ? e[g] : INFINITY, b = h ? e[g + 1] : -INFINITY;
            lo = g == 0 ? a : mn(lo, a);
            hi = g == 0 ? b : mx(hi, b);
        }
        olo[k] = mx(xlo[k], lo);
        ohi[k] = mn(xhi[k], hi);
    }
}

/* The boxes (Xlo, Xhi) (n, q), the ranges (lower, upper) (n, n) and the outputs (n, q),
 * float64 C-contiguous, the outputs writable; n, q from Xlo's shape. */
static int get_boxes(PyObject **objs, Py_buffer *views, int *n, int *q, const char *what)
{
    static const char *names[6] = {"Xlo", "Xhi", "lower", "upper", "out_lo", "out_hi"};
    for (int t = 0; t < 6; t++)
        if (get_buffer(objs[t], &views[t], "d", 8, names[t]) < 0)
            return -1;
    if (views[0].ndim != 2 || views[0].shape[1] < 1 || views[0].shape[1] > QMAX
        || views[0].shape[0] > INT32_MAX / 4) {
        PyErr_Format(PyExc_ValueError, "%s: Xlo must be (n, q), q in 1..3", what);
        return -1;
    }
    Py_ssize_t N = views[0].shape[0], Q = views[0].shape[1];
    if (views[1].len != views[0].len || views[4].len != views[0].len
        || views[5].len != views[0].len || views[2].len != N * N * 8
        || views[3].len != N * N * 8 || views[4].readonly || views[5].readonly) {
        PyErr_Format(PyExc_ValueError,
                     "%s: Xhi, out_lo, out_hi must be (n, q), lower and upper (n, n), "
                     "the outs writable", what);
        return -1;
    }
    *n = (int)N;
    *q = (int)Q;
    return 0;
}

PyDoc_STRVAR(sweep_doc,
"sweep(Xlo, Xhi, lower, upper, out_lo, out_hi) -> None\n\n"
"uncertainty.sweep_numpy: one Jacobi sweep of HC4-revise over every pair of the boxes\n"
"(Xlo, Xhi) (n, q), q <= 3, under the ranges (lower, upper) (n, n), all float64\n"
"C-contiguous; writes the new boxes to out_lo, out_hi (n, q).  Bitwise numpy's.");

static PyObject *py_sweep(PyObject *self, PyObject *args)
{
    (void)self;
    PyObject *o[6];
    Py_buffer v[6];
    memset(v, 0, sizeof(v));
    if (!PyArg_ParseTuple(args, "OOOOOO", &o[0], &o[1], &o[2], &o[3], &o[4], &o[5]))
        return NULL;
    int n, q;
    if (get_boxes(o, v, &n, &q, "sweep") < 0) {
        release(v, 6);
        return NULL;
    }
    Py_BEGIN_ALLOW_THREADS
    do_sweep(n, q, v[0].buf, v[1].buf, v[2].buf, v[3].buf, v[4].buf, v[5].buf);
    Py_END_ALLOW_THREADS
    release(v, 6);
    Py_RETURN_NONE;
}

PyDoc_STRVAR(cell_sweep_doc,
"cell_sweep(Xlo, Xhi, lower, upper, table, grid, mask, out_lo, out_hi) -> None\n\n"
"uncertainty.cell_sweep_numpy: each point's box of (Xlo, Xhi) (n, q), q <= 3, cut into\n"
"grid^q cells, a cell dropped where a pair of table (int64 (n, K), -1 padding) rules it out\n"
"under the ranges (lower, upper) (n, n) or mask (bool (n, grid^q), the angles' cells, or\n"
"None) does, the box shrunk to the hull of the cells left; writes out_lo, out_hi (n, q).\n"
"Bitwise numpy's.");

static PyObject *py_cell_sweep(PyObject *self, PyObject *args)
{
    (void)self;
    PyObject *o[6], *o_table, *o_mask;
    int grid;
    Py_buffer v[8];
    memset(v, 0, sizeof(v));
    if (!PyArg_ParseTuple(args, "OOOOOiOOO", &o[0], &o[1], &o[2], &o[3], &o_table, &grid,
                          &o_mask, &o[4], &o[5]))
        return NULL;
    int n, q, ok = 0;
    Cells S;
    memset(&S, 0, sizeof(S));
    if (get_boxes(o, v, &n, &q, "cell_sweep") < 0)
        goto done;
    if (grid < 1 || grid > 256) {
        PyErr_SetString(PyExc_ValueError, "cell_sweep: grid must be 1..256");
        goto done;
    }
    Py_ssize_t cells = 1;
    for (int k = 0; k < q; k++)
        cells *= grid;
    if (cells > (1 << 24)) {
        PyErr_SetString(PyExc_ValueError, "cell_sweep: too many cells");
        goto done;
    }
    if (get_buffer(o_table, &v[6], "qlLQ", 8, "table") < 0)
        goto done;
    if (v[6].ndim != 2 || v[6].shape[0] != n) {
        PyErr_SetString(PyExc_ValueError, "cell_sweep: table must be (n, K)");
        goto done;
    }
    S.K = (int)v[6].shape[1];
    S.table = v[6].buf;
    for (Py_ssize_t t = 0; t < (Py_ssize_t)n * S.K; t++)
        if (S.table[t] < -1 || S.table[t] >= n) {
            PyErr_SetString(PyExc_ValueError, "cell_sweep: table entry out of range");
            goto done;
        }
    if (o_mask != Py_None) {
        if (get_buffer(o_mask, &v[7], "?", 1, "mask") < 0)
            goto done;
        if (v[7].len != (Py_ssize_t)n * cells) {
            PyErr_SetString(PyExc_ValueError, "cell_sweep: mask must be (n, grid^q)");
            goto done;
        }
        S.mask = v[7].buf;
    }
    S.n = n;
    S.q = q;
    S.grid = grid;
    S.cells = (int)cells;
    S.Xlo = v[0].buf;
    S.Xhi = v[1].buf;
    S.lower = v[2].buf;
    S.upper = v[3].buf;
    S.olo = v[4].buf;
    S.ohi = v[5].buf;
    S.edges = malloc(sizeof(double) * (size_t)q * (grid + 1));
    S.near = malloc(sizeof(double) * (size_t)q * grid);
    S.far = malloc(sizeof(double) * (size_t)q * grid);
    S.ok = malloc((size_t)cells);
    S.held = malloc((size_t)q * grid);
    if (!S.edges || !S.near || !S.far || !S.ok || !S.held) {
        PyErr_NoMemory();
        goto done;
    }
    Py_BEGIN_ALLOW_THREADS
    for (int i = 0; i < n; i++)
        cell_point(&S, i);
    Py_END_ALLOW_THREADS
    ok = 1;
done:
    free(S.edges);
    free(S.near);
    free(S.far);
    free(S.ok);
    free(S.held);
    release(v, 8);
    if (!ok)
        return NULL;
    Py_RETURN_NONE;
}

PyDoc_STRVAR(outward_doc,
"outward(x, lo, hi) -> None\n\n"
"The kernel's outward rounding of each element of x (float64 C-contiguous): writes\n"
"nextafter(x, -inf) to lo and nextafter(x, inf) to hi (for the tests: np.nextafter's).");

static PyObject *py_outward(PyObject *self, PyObject *args)
{
    (void)self;
    PyObject *o[3];
    Py_buffer v[3];
    memset(v, 0, sizeof(v));
    if (!PyArg_ParseTuple(args, "OOO", &o[0], &o[1], &o[2]))
        return NULL;
    static const char *names[3] = {"x", "lo", "hi"};
    for (int t = 0; t < 3; t++)
        if (get_buffer(o[t], &v[t], "d", 8, names[t]) < 0) {
            release(v, 3);
            return NULL;
        }
    if (v[1].len != v[0].len || v[2].len != v[0].len || v[1].readonly || v[2].readonly) {
        PyErr_SetString(PyExc_ValueError, "outward: lo, hi must be as x, writable");
        release(v, 3);
        return NULL;
    }
    const double *x = v[0].buf;
    double *lo = v[1].buf, *hi = v[2].buf;
    for (Py_ssize_t t = 0; t < v[0].len / 8; t++) {
        lo[t] = dn(x[t]);
        hi[t] = up(x[t]);
    }
    release(v, 3);
    Py_RETURN_NONE;
}

static PyMethodDef methods[] = {
    {"sweep", py_sweep, METH_VARARGS, sweep_doc},
    {"cell_sweep", py_cell_sweep, METH_VARARGS, cell_sweep_doc},
    {"outward", py_outward, METH_VARARGS, outward_doc},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "_enclose",
    "Compiled sweeps of the uncertainty enclosure (see locsolve.uncertainty).", -1, methods,
};

PyMODINIT_FUNC PyInit__enclose(void) { return PyModule_Create(&module); }
