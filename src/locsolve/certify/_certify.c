/* The choice of a certificate's square system, compiled (locsolve.certify.system.select_rows).
 *
 * Gram-Schmidt with pivoting on the row norms over the (m, k) Jacobian of every pair: k
 * iterations of a dozen numpy calls on tiny arrays each, in one call.  Every number is
 * computed with the very IEEE double operations of the numpy reference
 * (system._select_rows), in the same order (no reassociation, no fused multiply-add: see
 * setup.py): every sum added in order from its first term, as cumsum's running sums (the
 * reference's _row_sums), sqrt correctly rounded, np.maximum's and argmax's NaN rules, so
 * the chosen rows are bitwise the reference's (tests/certify/test_certify_kernel.py).
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include "../_buffers.h"
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

/* a[0] + a[1] + ... in order (cumsum's last running sum) */
static inline double row_sum_sq(const double *a, Py_ssize_t k)
{
    double s = a[0] * a[0];
    for (Py_ssize_t c = 1; c < k; c++)
        s += a[c] * a[c];
    return s;
}

static inline double row_dot(const double *a, const double *b, Py_ssize_t k)
{
    double s = a[0] * b[0];
    for (Py_ssize_t c = 1; c < k; c++)
        s += a[c] * b[c];
    return s;
}

PyDoc_STRVAR(select_rows_doc,
"select_rows(J, forced, k, tiny, out) -> count\n\n"
"system._select_rows of J (m, kc) float64: the chosen rows' indices into out (int64, at\n"
"least k), in the order chosen; count: how many were chosen (k: a system, else None in\n"
"the reference).  tiny: numerics.TINY.  C-contiguous.  Bitwise the numpy reference's.");

static PyObject *py_select_rows(PyObject *self, PyObject *args)
{
    (void)self;
    PyObject *oJ, *oout;
    Py_ssize_t forced, k;
    double tiny;
    Py_buffer v[2];
    memset(v, 0, sizeof(v));
    if (!PyArg_ParseTuple(args, "OnndO", &oJ, &forced, &k, &tiny, &oout))
        return NULL;
    int ok = 0;
    Py_ssize_t count = 0;
    double *R = NULL, *vec = NULL;
    unsigned char *avail = NULL;
    if (get_buffer(oJ, &v[0], "d", 8, "J") < 0 || get_buffer(oout, &v[1], "qlLQ", 8, "out") < 0)
        goto done;
    if (v[0].ndim != 2 || v[0].shape[0] < 1 || v[0].shape[1] < 1) {
        PyErr_SetString(PyExc_ValueError, "select_rows: J must be (m, k), m, k >= 1");
        goto done;
    }
    Py_ssize_t m = v[0].shape[0], kc = v[0].shape[1];
    if (forced < 0 || forced > m || k < 0 || v[1].len < k * 8 || v[1].readonly) {
        PyErr_SetString(PyExc_ValueError, "select_rows: forced or k out of range (or out short)");
        goto done;
    }
    const double *J = v[0].buf;
    int64_t *out = v[1].buf;
    R = malloc(sizeof(double) * (size_t)(m * kc));
    vec = malloc(sizeof(double) * (size_t)kc);
    avail = malloc((size_t)m);
    if (!R || !vec || !avail) {
        PyErr_NoMemory();
        goto done;
    }
    Py_BEGIN_ALLOW_THREADS
    /* R = J / maximum(sqrt(row sums of J * J), tiny) */
    for (Py_ssize_t p = 0; p < m; p++) {
        const double *jp = J + p * kc;
        double s = sqrt(row_sum_sq(jp, kc));
        double d = (isnan(s) || s >= tiny) ? s : tiny;
        for (Py_ssize_t c = 0; c < kc; c++)
            R[p * kc + c] = jp[c] / d;
        avail[p] = 1;
    }
    Py_ssize_t bounds[2][2] = {{0, forced}, {forced, m}};
    for (int g = 0; g < 2; g++) {
        Py_ssize_t start = bounds[g][0], stop = bounds[g][1];
        while (count < k && stop > start) {
            /* argmax of the norms (-1 for the rows taken): the first NaN, else the first max */
            Py_ssize_t best = start;
            double top = 0.0;
            for (Py_ssize_t p = start; p < stop; p++) {
                double x = avail[p] ? sqrt(row_sum_sq(R + p * kc, kc)) : -1.0;
                if (p == start || isnan(x) || x > top) {
                    best = p;
                    top = x;
                    if (isnan(x))
                        break;
                }
            }
            if (top < 1e-10)
                break;
            const double *r = R + best * kc;
            double nr = sqrt(row_sum_sq(r, kc));
            for (Py_ssize_t c = 0; c < kc; c++)
                vec[c] = r[c] / nr;
            /* R -= (row sums of R * v)[:, None] * v, every row from its old values */
            for (Py_ssize_t p = 0; p < m; p++) {
                double *rp = R + p * kc;
                double t = row_dot(rp, vec, kc);
                for (Py_ssize_t c = 0; c < kc; c++)
                    rp[c] -= t * vec[c];
            }
            out[count++] = (int64_t)best;
            avail[best] = 0;
        }
    }
    Py_END_ALLOW_THREADS
    ok = 1;
done:
    free(R);
    free(vec);
    free(avail);
    release(v, 2);
    if (!ok)
        return NULL;
    return PyLong_FromSsize_t(count);
}


/* ---- the Krawczyk operator (system.System._krawczyk) ---------------------------------- */

static inline double dn(double x) { return nextafter(x, -INFINITY); }
static inline double upw(double x) { return nextafter(x, INFINITY); }
/* np.maximum / np.minimum: a NaN propagates */
static inline double nmax(double a, double b) { return (a >= b || isnan(a)) ? a : b; }
static inline double nmin(double a, double b) { return (a <= b || isnan(a)) ? a : b; }

/* row i of A (k, L) times b (L,), strided by bs, summed in order (cumsum's last sum);
 * absa: |A| */
static inline double odot(const double *a, const double *b, Py_ssize_t L, Py_ssize_t bs,
                          int absa, int absb)
{
    double s = 0.0;
    for (Py_ssize_t l = 0; l < L; l++) {
        double x = absa ? fabs(a[l]) : a[l];
        double y = absb ? fabs(b[l * bs]) : b[l * bs];
        double t = x * y;
        s = l ? s + t : t;
    }
    return s;
}

PyDoc_STRVAR(krawczyk_doc,
"krawczyk(z, M, lo, hi, rhs, ai, aj, u, tiny, klo, khi) -> norm\n\n"
"system.System._krawczyk of the square system (k pairs, k free coordinates): z, lo, hi,\n"
"rhs (k,), M (k, k) float64, ai, aj (k, q) int64 in [0, k] (k: a fixed coordinate, 0);\n"
"the image into klo, khi (k,); returns the bound of || I - M J ||_inf.  u, tiny:\n"
"numerics.U, numerics.TINY.  C-contiguous.  Bitwise the numpy reference's.");

static PyObject *py_krawczyk(PyObject *self, PyObject *args)
{
    (void)self;
    PyObject *o[9];
    double U, tiny;
    Py_buffer v[9];
    memset(v, 0, sizeof(v));
    if (!PyArg_ParseTuple(args, "OOOOOOOddOO", &o[0], &o[1], &o[2], &o[3], &o[4], &o[5],
                          &o[6], &U, &tiny, &o[7], &o[8]))
        return NULL;
    int ok = 0;
    double norm = 0.0;
    double *W = NULL;
    static const char *names[9] = {"z", "M", "lo", "hi", "rhs", "ai", "aj", "klo", "khi"};
    for (int t = 0; t < 9; t++) {
        int idx = (t == 5 || t == 6);
        if (get_buffer(o[t], &v[t], idx ? "qlLQ" : "d", 8, names[t]) < 0)
            goto done;
    }
    if (v[0].ndim != 1 || v[0].shape[0] < 1) {
        PyErr_SetString(PyExc_ValueError, "krawczyk: z must be (k,), k >= 1");
        goto done;
    }
    Py_ssize_t k = v[0].shape[0];
    if (v[1].ndim != 2 || v[1].shape[0] != k || v[1].shape[1] != k || v[5].ndim != 2
        || v[5].shape[0] != k || v[6].ndim != 2 || v[6].shape[0] != k
        || v[6].shape[1] != v[5].shape[1] || v[5].shape[1] < 1) {
        PyErr_SetString(PyExc_ValueError, "krawczyk: M must be (k, k), ai and aj (k, q)");
        goto done;
    }
    for (int t = 2; t < 9; t++) {
        if (t == 5 || t == 6)
            continue;
        if (v[t].ndim != 1 || v[t].shape[0] != k) {
            PyErr_Format(PyExc_ValueError, "krawczyk: %s must be (k,)", names[t]);
            goto done;
        }
    }
    if (v[7].readonly || v[8].readonly) {
        PyErr_SetString(PyExc_ValueError, "krawczyk: klo, khi must be writable");
        goto done;
    }
    Py_ssize_t q = v[5].shape[1];
    const int64_t *ai = v[5].buf, *aj = v[6].buf;
    for (Py_ssize_t t = 0; t < k * q; t++) {
        if (ai[t] < 0 || ai[t] > k || aj[t] < 0 || aj[t] > k) {
            PyErr_SetString(PyExc_ValueError, "krawczyk: an index of ai or aj out of [0, k]");
            goto done;
        }
    }
    const double *z = v[0].buf, *M = v[1].buf, *lo = v[2].buf, *hi = v[3].buf, *rhs = v[4].buf;
    double *klo = v[7].buf, *khi = v[8].buf;
    Py_ssize_t k1 = k + 1;
    /* Jlo, Jhi (k, k + 1); Jc, Jr, Rc, Rr (k, k); zp, zlo, zhi (k + 1); fc, fr, vc, vr (k) */
    size_t total = (size_t)(2 * k * k1 + 4 * k * k + 3 * k1 + 4 * k);
    W = calloc(total, sizeof(double));
    if (!W) {
        PyErr_NoMemory();
        goto done;
    }
    Py_BEGIN_ALLOW_THREADS
    double *Jlo = W, *Jhi = Jlo + k * k1, *Jc = Jhi + k * k1, *Jr = Jc + k * k;
    double *Rc = Jr + k * k, *Rr = Rc + k * k, *zp = Rr + k * k, *zlo = zp + k1;
    double *zhi = zlo + k1, *fc = zhi + k1, *fr = fc + k, *vc = fr + k, *vr = vc + k;
    const double c4 = 1.0 + 4.0 * U, c8 = 1.0 + 8.0 * U, u4 = 4.0 * U;
    const double g = 2.0 * (double)(k + 3) * U, g1 = 1.0 + g, tl = (double)(k + 1) * tiny;
    for (Py_ssize_t i = 0; i < k; i++) {
        zp[i] = z[i];
        zlo[i] = lo[i];
        zhi[i] = hi[i];
    }
    /* F(z): iv_sqdist of the point, minus rhs, midpoint-radius */
    for (Py_ssize_t p = 0; p < k; p++) {
        double slo = 0.0, shi = 0.0;
        for (Py_ssize_t r = 0; r < q; r++) {
            double xi = zp[ai[p * q + r]], xj = zp[aj[p * q + r]];
            double dlo = dn(xi - xj), dhi = upw(xi - xj);
            double lo2 = dlo * dlo, hi2 = dhi * dhi;
            double sh = upw(nmax(lo2, hi2));
            double sl = (dlo <= 0.0 && dhi >= 0.0) ? 0.0 : nmax(dn(nmin(lo2, hi2)), 0.0);
            if (r == 0) {
                slo = sl;
                shi = sh;
            } else {
                slo = dn(slo + sl);
                shi = upw(shi + sh);
            }
        }
        slo = nmax(slo, 0.0);
        double flo = dn(slo - rhs[p]), fhi = upw(shi - rhs[p]);
        double c = 0.5 * (flo + fhi);
        fc[p] = c;
        fr[p] = nmax(fhi - c, c - flo) * c4 + tiny;
    }
    /* the interval Jacobian over [lo, hi]: the first points' columns, then the second's */
    for (Py_ssize_t p = 0; p < k; p++) {
        for (Py_ssize_t r = 0; r < q; r++) {
            int64_t a = ai[p * q + r], b = aj[p * q + r];
            double dlo = dn(zlo[a] - zhi[b]), dhi = upw(zhi[a] - zlo[b]);
            Jlo[p * k1 + a] = 2.0 * dlo;
            Jhi[p * k1 + a] = 2.0 * dhi;
        }
        for (Py_ssize_t r = 0; r < q; r++) {
            int64_t a = ai[p * q + r], b = aj[p * q + r];
            double dlo = dn(zlo[a] - zhi[b]), dhi = upw(zhi[a] - zlo[b]);
            Jlo[p * k1 + b] = -(2.0 * dhi);
            Jhi[p * k1 + b] = -(2.0 * dlo);
        }
        for (Py_ssize_t c = 0; c < k; c++) {
            double l = Jlo[p * k1 + c], h = Jhi[p * k1 + c];
            double m = 0.5 * (l + h);
            Jc[p * k + c] = m;
            Jr[p * k + c] = nmax(h - m, m - l) * c4 + tiny;
        }
    }
    /* R = I - M J: Rc, Rr */
    for (Py_ssize_t i = 0; i < k; i++) {
        const double *mi = M + i * k;
        for (Py_ssize_t j = 0; j < k; j++) {
            double mjc = odot(mi, Jc + j, k, k, 0, 0);
            double a1 = odot(mi, Jr + j, k, k, 1, 0);
            double a2 = odot(mi, Jc + j, k, k, 1, 1);
            double mjr = (a1 + g * a2) * g1 + tl;
            double rc = (i == j ? 1.0 : 0.0) - mjc;
            Rc[i * k + j] = rc;
            Rr[i * k + j] = (mjr + U * fabs(rc)) * c4 + tiny;
        }
    }
    for (Py_ssize_t i = 0; i < k; i++) {
        double l = dn(lo[i] - z[i]), h = upw(hi[i] - z[i]);
        double m = 0.5 * (l + h);
        vc[i] = m;
        vr[i] = nmax(h - m, m - l) * c4 + tiny;
    }
    double top = 0.0;
    for (Py_ssize_t i = 0; i < k; i++) {
        const double *rc = Rc + i * k, *rr = Rr + i * k, *mi = M + i * k;
        /* R v: mul_real_interval(Rc, vc, 0), then abs_mul(|Rc|, vr), abs_mul(Rr, |vc| + vr) */
        double rvc = odot(rc, vc, k, 1, 0, 0);
        double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0, sn = 0.0;
        for (Py_ssize_t l = 0; l < k; l++) {
            double ar = fabs(rc[l]);
            double t0 = ar * 0.0, t1 = ar * fabs(vc[l]), t2 = ar * vr[l];
            double t3 = rr[l] * upw(fabs(vc[l]) + vr[l]), tn = (ar + rr[l]) * 1.0;
            if (l) {
                s0 += t0; s1 += t1; s2 += t2; s3 += t3; sn += tn;
            } else {
                s0 = t0; s1 = t1; s2 = t2; s3 = t3; sn = tn;
            }
        }
        double rvr = (s0 + g * s1) * g1 + tl;
        rvr = (rvr + (s2 * g1 + tl)) + (s3 * g1 + tl);
        double mc = odot(mi, fc, k, 1, 0, 0);
        double mr = (odot(mi, fr, k, 1, 1, 0) + g * odot(mi, fc, k, 1, 1, 1)) * g1 + tl;
        double Kc = (z[i] - mc) + rvc;
        double Kr = ((mr + rvr) * c8 + u4 * ((fabs(z[i]) + fabs(mc)) + fabs(rvc))) + tiny;
        klo[i] = dn(Kc - Kr);
        khi[i] = upw(Kc + Kr);
        double rown = sn * g1 + tl;
        /* np.max: the first NaN, else the largest */
        if (i == 0 || (!isnan(top) && (isnan(rown) || rown > top)))
            top = rown;
    }
    norm = upw(top * c4);
    Py_END_ALLOW_THREADS
    ok = 1;
done:
    free(W);
    release(v, 9);
    if (!ok)
        return NULL;
    return PyFloat_FromDouble(norm);
}

static PyMethodDef methods[] = {
    {"select_rows", py_select_rows, METH_VARARGS, select_rows_doc},
    {"krawczyk", py_krawczyk, METH_VARARGS, krawczyk_doc},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "_certify",
    "The compiled choice of a certificate's square system (see locsolve.certify.system).", -1,
    methods,
};

PyMODINIT_FUNC PyInit__certify(void) { return PyModule_Create(&module); }
