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

static PyMethodDef methods[] = {
    {"select_rows", py_select_rows, METH_VARARGS, select_rows_doc},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "_certify",
    "The compiled choice of a certificate's square system (see locsolve.certify.system).", -1,
    methods,
};

PyMODINIT_FUNC PyInit__certify(void) { return PyModule_Create(&module); }
