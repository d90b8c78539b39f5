/* The buffers the compiled kernels take (bounds/_sweep.c, _enclose.c, _walk.c, _lm.c): one
 * definition of how an argument is checked and released.
 *
 * get_buffer: obj's C-contiguous buffer into view, refused (TypeError naming `what`, view
 * released) unless its items are `itemsize` bytes of one of the struct formats in `fmt`
 * (a byte-order prefix of native order allowed); release: every view of `views` that holds
 * an object (a view never filled, zeroed by the caller, is skipped). */
#ifndef LOCSOLVE_BUFFERS_H
#define LOCSOLVE_BUFFERS_H

#include <Python.h>
#include <string.h>

static int get_buffer(PyObject *obj, Py_buffer *view, const char *fmt, Py_ssize_t itemsize,
                      const char *what)
{
    if (PyObject_GetBuffer(obj, view, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0)
        return -1;
    const char *f = view->format ? view->format : "B";
    if (*f == '<' || *f == '=' || *f == '@')
        f++;
    if (view->itemsize != itemsize || strchr(fmt, *f) == NULL) {
        PyErr_Format(PyExc_TypeError, "%s: wrong dtype (format %s)", what, view->format);
        PyBuffer_Release(view);
        return -1;
    }
    return 0;
}

static inline void release(Py_buffer *views, int count)
{
    for (int t = 0; t < count; t++)
        if (views[t].obj)
            PyBuffer_Release(&views[t]);
}

#endif
