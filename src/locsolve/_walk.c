/* The walks of the sampled radius, compiled (locsolve.sampling._farthest_all).
 *
 * sampling._farthest_all_numpy moves the estimate E along each direction h (the points
 * `free`) as far as sampling._box_test's `meets` accepts the configuration: doubling from a
 * first step while below the scale, then SAMPLE_BISECTIONS bisections.  numpy tests every
 * doubling of every walk at once, then each bisection of all walks at once; here each walk is
 * walked on its own, its doublings only up to the first that fails (meets is a function of one
 * configuration: the verdicts, so the steps, are the same).  Every number is computed with the
 * very IEEE double operations of the numpy code, in the same order (no reassociation, no fused
 * multiply-add: see setup.py): a configuration's moving points are base + (alpha * h), a
 * pair's squared distance sampling._squares' sum of the differences' squares (for q = 3
 * (d0 d0 + d2 d2) + d1 d1, the order einsum summed it in), an anchor's distance its square
 * root, so the configurations and steps are bitwise numpy's (tests/model/test_walk_kernel.py).
 *
 * Only the pairs and anchors are tested here: for problems whose box test also checks
 * orientation signs or angles (in Python), sampling runs the numpy walks.  The signs of the
 * walks (random draws) are drawn by the caller, in numpy's order, into the first steps.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include "_buffers.h"
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#define QMAX 3

typedef struct {
    int n, q, nf, pairs, anchors;
    const double *E, *L, *U, *at, *reach;
    const int64_t *free, *iu, *ju, *held;
    double *Y; /* the configuration tested: E outside the free points */
} Test;

/* sampling._squares of one difference d (q values) */
static inline double squares(const double *d, int q)
{
    if (q == 1)
        return d[0] * d[0];
    if (q == 2)
        return d[0] * d[0] + d[1] * d[1];
    return (d[0] * d[0] + d[2] * d[2]) + d[1] * d[1];
}

/* at(): the free points of T->Y at base + alpha h (base = E[free]) */
static void place(Test *T, const double *h, double alpha)
{
    int q = T->q;
    for (int f = 0; f < T->nf; f++) {
        const double *b = T->E + (size_t)T->free[f] * q;
        double *y = T->Y + (size_t)T->free[f] * q;
        for (int k = 0; k < q; k++)
            y[k] = b[k] + alpha * h[(size_t)f * q + k];
    }
}

/* meets() of the configuration at alpha: _pairs_meet and _anchors_meet of the moving pairs
 * and anchors (numpy's comparisons: a NaN fails) */
static int meets(Test *T, const double *h, double alpha)
{
    int q = T->q;
    double d[QMAX];
    place(T, h, alpha);
    for (int p = 0; p < T->pairs; p++) {
        const double *a = T->Y + (size_t)T->iu[p] * q, *b = T->Y + (size_t)T->ju[p] * q;
        for (int k = 0; k < q; k++)
            d[k] = a[k] - b[k];
        double s = squares(d, q);
        if (!(s >= T->L[p] && s <= T->U[p]))
            return 0;
    }
    for (int c = 0; c < T->anchors; c++) {
        const double *a = T->Y + (size_t)T->held[c] * q, *x = T->at + (size_t)c * q;
        for (int k = 0; k < q; k++)
            d[k] = a[k] - x[k];
        if (!(sqrt(squares(d, q)) <= T->reach[c]))
            return 0;
    }
    return 1;
}

/* one walk: the doublings from `step` while |step| top < size (at most `doublings`), up to
 * the first that fails, then `bisections` bisections; its last step inside (0: none) */
static double walk(Test *T, const double *h, double step, double top, double size,
                   long doublings, int bisections)
{
    double lo = 0.0, hi;
    long count = 0;
    for (;;) {
        if (!(fabs(step) * top < size) || count >= doublings) {
            hi = step; /* the chain passed: the step after it */
            break;
        }
        if (!meets(T, h, step)) {
            hi = step;
            break;
        }
        lo = step;
        step = 2.0 * step;
        count++;
    }
    for (int b = 0; b < bisections; b++) {
        double mid = 0.5 * (lo + hi);
        if (meets(T, h, mid))
            lo = mid;
        else
            hi = mid;
    }
    return lo;
}

static int indices_ok(const int64_t *idx, Py_ssize_t count, int n)
{
    for (Py_ssize_t t = 0; t < count; t++)
        if (idx[t] < 0 || idx[t] >= n)
            return 0;
    return 1;
}

#define NBUF 13

PyDoc_STRVAR(walks_doc,
"walks(E, free, H, first, top, size, iu, ju, L, U, held, at, reach, doublings, bisections,\n"
"      lo, Ys) -> None\n\n"
"sampling._farthest_all_numpy's walks for a box test of pairs and anchors only: E (n, q),\n"
"q <= 3, free (nf,) int64, H (W, nf, q) the directions, first (W,) the first steps (the\n"
"signs drawn), top (W,) the directions' largest |h|, size the scale; the moving pairs iu,\n"
"ju (P,) int64 with their ranges L, U (P,), the moving anchors held (A,) int64 at at (A, q)\n"
"within reach (A,).  Writes each walk's last step inside to lo (W,) (0: none) and its\n"
"configuration (E, the free points at E[free] + lo h) to Ys (W, n, q).  All float64\n"
"C-contiguous.  Bitwise numpy's.");

static PyObject *py_walks(PyObject *self, PyObject *args)
{
    (void)self;
    PyObject *o[NBUF], *o_lo, *o_Ys;
    double size;
    long doublings;
    int bisections;
    Py_buffer v[NBUF + 1];
    memset(v, 0, sizeof(v));
    if (!PyArg_ParseTuple(args, "OOOOOdOOOOOOOliOO", &o[0], &o[1], &o[2], &o[3], &o[4], &size,
                          &o[5], &o[6], &o[7], &o[8], &o[9], &o[10], &o[11], &doublings,
                          &bisections, &o_lo, &o_Ys))
        return NULL;
    static const char *names[NBUF] = {"E", "free", "H", "first", "top", "iu", "ju", "L", "U",
                                      "held", "at", "reach", "lo"};
    static const int ints[NBUF] = {0, 1, 0, 0, 0, 1, 1, 0, 0, 1, 0, 0, 0};
    o[12] = o_lo;
    int ok = 0;
    Test T;
    memset(&T, 0, sizeof(T));
    for (int t = 0; t < NBUF; t++)
        if (get_buffer(o[t], &v[t], ints[t] ? "qlLQ" : "d", 8, names[t]) < 0)
            goto done;
    if (get_buffer(o_Ys, &v[NBUF], "d", 8, "Ys") < 0)
        goto done;
    if (v[0].ndim != 2 || v[0].shape[1] < 1 || v[0].shape[1] > QMAX
        || v[0].shape[0] > INT32_MAX / 4) {
        PyErr_SetString(PyExc_ValueError, "walks: E must be (n, q), q in 1..3");
        goto done;
    }
    int n = (int)v[0].shape[0], q = (int)v[0].shape[1];
    Py_ssize_t nf = v[1].len / 8, W = v[3].len / 8, P = v[5].len / 8, A = v[9].len / 8;
    if (v[2].len != W * nf * q * 8 || v[4].len != W * 8 || v[6].len != P * 8
        || v[7].len != P * 8 || v[8].len != P * 8 || v[10].len != A * q * 8
        || v[11].len != A * 8 || v[12].len != W * 8 || v[NBUF].len != W * n * q * 8
        || v[12].readonly || v[NBUF].readonly || nf > n || P > INT32_MAX || A > INT32_MAX) {
        PyErr_SetString(PyExc_ValueError, "walks: inconsistent shapes (or outputs read-only)");
        goto done;
    }
    T.n = n;
    T.q = q;
    T.nf = (int)nf;
    T.pairs = (int)P;
    T.anchors = (int)A;
    T.E = v[0].buf;
    T.free = v[1].buf;
    T.iu = v[5].buf;
    T.ju = v[6].buf;
    T.L = v[7].buf;
    T.U = v[8].buf;
    T.held = v[9].buf;
    T.at = v[10].buf;
    T.reach = v[11].buf;
    if (!indices_ok(T.free, nf, n) || !indices_ok(T.iu, P, n) || !indices_ok(T.ju, P, n)
        || !indices_ok(T.held, A, n)) {
        PyErr_SetString(PyExc_ValueError, "walks: index out of range");
        goto done;
    }
    T.Y = malloc(sizeof(double) * ((size_t)n * q + 1));
    if (!T.Y) {
        PyErr_NoMemory();
        goto done;
    }
    const double *H = v[2].buf, *first = v[3].buf, *top = v[4].buf;
    double *lo = v[12].buf, *Ys = v[NBUF].buf;
    Py_BEGIN_ALLOW_THREADS
    memcpy(T.Y, T.E, sizeof(double) * (size_t)n * q);
    for (Py_ssize_t w = 0; w < W; w++) {
        const double *h = H + (size_t)w * nf * q;
        lo[w] = walk(&T, h, first[w], top[w], size, doublings, bisections);
        place(&T, h, lo[w]);
        memcpy(Ys + (size_t)w * n * q, T.Y, sizeof(double) * (size_t)n * q);
    }
    Py_END_ALLOW_THREADS
    ok = 1;
done:
    free(T.Y);
    release(v, NBUF + 1);
    if (!ok)
        return NULL;
    Py_RETURN_NONE;
}

static PyMethodDef methods[] = {
    {"walks", py_walks, METH_VARARGS, walks_doc},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "_walk",
    "Compiled walks of the sampled radius (see locsolve.sampling).", -1, methods,
};

PyMODINIT_FUNC PyInit__walk(void) { return PyModule_Create(&module); }
