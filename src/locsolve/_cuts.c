/* The cut vertices of a graph without a few points, for many such sets at once, compiled
 * (locsolve.flips.cut_table).
 *
 * flips.hinges asks, for every set R of dimension - 1 points, which points disconnect the
 * measured graph without R: in 3-D that is one Hopcroft-Tarjan search per pair of points,
 * thousands of them, each a Python loop over every edge.  This is the same search,
 * flips.cut_vertices line for line (iterative, the same visiting order), in C: it returns
 * the same sets (tests/bnp/test_flips.py checks it against the Python function).
 *
 * cut_table(indptr, indices, seeds, out): the graph in CSR form (int64 indptr of n + 1
 * entries, int64 indices), seeds an int64 (m, k) array of removed points, out a uint8 (m, n)
 * array that receives 1 at every cut vertex of the graph without seeds[j].
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

static int get_buffer(PyObject *obj, Py_buffer *view, const char *fmt, int writable)
{
    int flags = PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | (writable ? PyBUF_WRITABLE : 0);
    if (PyObject_GetBuffer(obj, view, flags) < 0)
        return -1;
    if (strcmp(view->format, fmt) != 0 && !(fmt[0] == 'q' && strcmp(view->format, "l") == 0
                                            && view->itemsize == 8)) {
        PyErr_Format(PyExc_TypeError, "expected a buffer of format %s, got %s", fmt,
                     view->format);
        PyBuffer_Release(view);
        return -1;
    }
    return 0;
}

/* flips.cut_vertices of one removed set: depth and low as there, the stack holds (v, parent,
 * next neighbour position) */
static void cuts_of(Py_ssize_t n, const int64_t *indptr, const int64_t *indices,
                    const uint8_t *removed, int64_t *depth, int64_t *low, int64_t *sv,
                    int64_t *sp, int64_t *si, uint8_t *out)
{
    for (Py_ssize_t v = 0; v < n; v++)
        depth[v] = -1;
    for (Py_ssize_t root = 0; root < n; root++) {
        if (removed[root] || depth[root] >= 0)
            continue;
        depth[root] = 0;
        int64_t children = 0;
        Py_ssize_t top = 0;
        sv[0] = root;
        sp[0] = -1;
        si[0] = indptr[root];
        while (top >= 0) {
            int64_t v = sv[top], parent = sp[top];
            int advanced = 0;
            while (si[top] < indptr[v + 1]) {
                int64_t w = indices[si[top]++];
                if (removed[w] || w == parent)
                    continue;
                if (depth[w] < 0) {
                    depth[w] = low[w] = depth[v] + 1;
                    top++;
                    sv[top] = w;
                    sp[top] = v;
                    si[top] = indptr[w];
                    advanced = 1;
                    break;
                }
                if (depth[w] < low[v])
                    low[v] = depth[w];
            }
            if (advanced)
                continue;
            top--;
            if (parent < 0)
                continue;
            if (low[v] < low[parent])
                low[parent] = low[v];
            if (parent == root)
                children++;
            else if (low[v] >= depth[parent])
                out[parent] = 1;
        }
        if (children > 1)
            out[root] = 1;
        low[root] = 0;
    }
}

static PyObject *cut_table(PyObject *self, PyObject *args)
{
    PyObject *o_ptr, *o_idx, *o_seeds, *o_out;
    if (!PyArg_ParseTuple(args, "OOOO", &o_ptr, &o_idx, &o_seeds, &o_out))
        return NULL;
    Py_buffer b_ptr = {0}, b_idx = {0}, b_seeds = {0}, b_out = {0};
    PyObject *result = NULL;
    int64_t *work = NULL;
    uint8_t *removed = NULL;
    if (get_buffer(o_ptr, &b_ptr, "q", 0) < 0 || get_buffer(o_idx, &b_idx, "q", 0) < 0
        || get_buffer(o_seeds, &b_seeds, "q", 0) < 0 || get_buffer(o_out, &b_out, "B", 1) < 0)
        goto done;
    Py_ssize_t n = b_ptr.len / 8 - 1;
    Py_ssize_t m = b_seeds.ndim == 2 ? b_seeds.shape[0] : 0;
    Py_ssize_t k = b_seeds.ndim == 2 ? b_seeds.shape[1] : 0;
    if (n < 0 || b_out.len != m * n || b_seeds.ndim != 2) {
        PyErr_SetString(PyExc_ValueError, "cut_table: shapes do not fit");
        goto done;
    }
    const int64_t *indptr = b_ptr.buf, *indices = b_idx.buf, *seeds = b_seeds.buf;
    uint8_t *out = b_out.buf;
    work = malloc(sizeof(int64_t) * 5 * (size_t)(n + 1));
    removed = calloc((size_t)n + 1, 1);
    if (!work || !removed) {
        PyErr_NoMemory();
        goto done;
    }
    int64_t *depth = work, *low = work + (n + 1), *sv = work + 2 * (n + 1),
            *sp = work + 3 * (n + 1), *si = work + 4 * (n + 1);
    Py_BEGIN_ALLOW_THREADS
    for (Py_ssize_t j = 0; j < m; j++) {
        for (Py_ssize_t c = 0; c < k; c++)
            removed[seeds[j * k + c]] = 1;
        cuts_of(n, indptr, indices, removed, depth, low, sv, sp, si, out + j * n);
        for (Py_ssize_t c = 0; c < k; c++)
            removed[seeds[j * k + c]] = 0;
    }
    Py_END_ALLOW_THREADS
    result = Py_None;
    Py_INCREF(result);
done:
    free(work);
    free(removed);
    if (b_ptr.obj) PyBuffer_Release(&b_ptr);
    if (b_idx.obj) PyBuffer_Release(&b_idx);
    if (b_seeds.obj) PyBuffer_Release(&b_seeds);
    if (b_out.obj) PyBuffer_Release(&b_out);
    return result;
}

static PyMethodDef methods[] = {
    {"cut_table", cut_table, METH_VARARGS,
     "cut_table(indptr, indices, seeds, out): the cut vertices of the graph without each "
     "seed set (flips.cut_vertices for many sets)."},
    {NULL, NULL, 0, NULL}};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_cuts", NULL, -1, methods};

PyMODINIT_FUNC PyInit__cuts(void) { return PyModule_Create(&module); }
