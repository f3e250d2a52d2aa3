/* The flat pad's contact patch, compiled: one module function of wiping.cell._physics_loop (the
 * extension is built from _physics_loop.c and this file; see wiping/cell/patch.py, whose
 * ContactPatch.update_python is the reference this code mirrors sum by sum). It reads the
 * bindings' NumPy views of MuJoCo's current contacts through the buffer protocol and knows none
 * of MuJoCo's structures.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <string.h>

/* wiping.cell.patch.ContactPatch.update_python, compiled (the same forces, in the same order):
 *
 * contact_patch(efc_force, geom, efc_address, dim, pos, pair, elliptic, xpos, xmat, forces, cop,
 *               share, min_force) -> (fraction, mask)
 *
 * the arrays are the bindings' views of the current contacts (geom (ncon, 2), efc_address and dim
 * (ncon,), pos (ncon, 3), any strides), efc_force, the face body's xpos (3) and xmat (9), the
 * (ngeom²,) int32 table of a geom pair's element (n: none); writes each element's normal force into
 * forces (n) and the centre of pressure (face frame) into cop (2). */
static int get_view(PyObject *obj, Py_buffer *view, int writable, const char *format, int ndim,
                    const char *what)
{
    int flags = PyBUF_STRIDES | PyBUF_FORMAT | (writable ? PyBUF_WRITABLE : 0);
    if (PyObject_GetBuffer(obj, view, flags) < 0)
        return -1;
    if (view->ndim != ndim || strcmp(view->format, format) != 0) {
        PyErr_Format(PyExc_ValueError, "%s must be a %d-D array of format '%s'", what, ndim,
                     format);
        PyBuffer_Release(view);
        return -1;
    }
    return 0;
}

#define AT(view, type, i) (*(type *)((char *)(view).buf + (i) * (view).strides[0]))
#define AT2(view, type, i, j) \
    (*(type *)((char *)(view).buf + (i) * (view).strides[0] + (j) * (view).strides[1]))

static PyObject *contact_patch(PyObject *mod, PyObject *const *args, Py_ssize_t nargs)
{
    static const char *formats[11] = {"d", "i", "i", "i", "d", "i", NULL, "d", "d", "d", "d"};
    static const int ndims[11] = {1, 2, 1, 1, 2, 1, 0, 1, 1, 1, 1};
    static const char *names[11] = {"efc_force", "geom", "efc_address", "dim", "pos", "pair",
                                    NULL, "xpos", "xmat", "forces", "cop"};
    Py_buffer v[11];
    int got = 0;
    PyObject *result = NULL;
    (void)mod;
    if (nargs != 13) {
        PyErr_SetString(PyExc_TypeError, "contact_patch takes 13 arguments");
        return NULL;
    }
    int elliptic = PyObject_IsTrue(args[6]);
    double share = PyFloat_AsDouble(args[11]), min_force = PyFloat_AsDouble(args[12]);
    if (elliptic < 0 || PyErr_Occurred())
        return NULL;
    for (; got < 11; got++) {
        if (got == 6) {
            memset(&v[6], 0, sizeof(Py_buffer));
            continue;
        }
        if (get_view(args[got], &v[got], got >= 9, formats[got], ndims[got], names[got]) < 0)
            goto done;
    }
    Py_ssize_t ncon = v[1].shape[0], nefc = v[0].shape[0], n = v[9].shape[0];
    Py_ssize_t npair = v[5].shape[0], ng = (Py_ssize_t)(sqrt((double)npair) + 0.5);
    if (ng * ng != npair || v[1].shape[1] != 2 || v[4].shape[1] != 3 || v[2].shape[0] != ncon ||
        v[3].shape[0] != ncon || v[4].shape[0] != ncon || v[7].shape[0] != 3 ||
        v[8].shape[0] != 9 || v[10].shape[0] != 2) {
        PyErr_SetString(PyExc_ValueError, "contact_patch: inconsistent shapes");
        goto done;
    }
    double w[3] = {0.0, 0.0, 0.0}, total = 0.0;
    for (Py_ssize_t e = 0; e < n; e++)
        AT(v[9], double, e) = 0.0;
    for (Py_ssize_t i = 0; i < ncon; i++) {
        int g0 = AT2(v[1], int, i, 0), g1 = AT2(v[1], int, i, 1);
        int dim = AT(v[3], int, i); /* the normal row (elliptic, frictionless), or the edges */
        Py_ssize_t a = AT(v[2], int, i), rows = (elliptic || dim == 1) ? 1 : 2 * (dim - 1);
        if (g0 < 0 || g1 < 0 || g0 >= ng || g1 >= ng || a < 0 || a + rows > nefc)
            continue;
        Py_ssize_t e = AT(v[5], int, g0 * ng + g1);
        if (e < 0 || e >= n)
            continue;
        double fn = 0.0;
        for (Py_ssize_t r = 0; r < rows; r++)
            fn += AT(v[0], double, a + r);
        AT(v[9], double, e) += fn;
        for (int k = 0; k < 3; k++)
            w[k] += fn * AT2(v[4], double, i, k);
    }
    for (Py_ssize_t e = 0; e < n; e++)
        total += AT(v[9], double, e);
    double fraction = 0.0;
    unsigned long long mask = 0;
    AT(v[10], double, 0) = 0.0;
    AT(v[10], double, 1) = 0.0;
    if (total >= min_force) {
        double c[2] = {0.0, 0.0};
        for (int j = 0; j < 2; j++)
            for (int k = 0; k < 3; k++)
                c[j] += (w[k] - total * AT(v[7], double, k)) * AT(v[8], double, 3 * k + j);
        AT(v[10], double, 0) = c[0] / total;
        AT(v[10], double, 1) = -c[1] / total; /* face y: -body y */
        Py_ssize_t on = 0;
        for (Py_ssize_t e = 0; e < n && e < 64; e++) /* the caller keeps n <= 62 */
            if (AT(v[9], double, e) > share * total) {
                on++;
                mask |= 1ULL << e;
            }
        fraction = (double)on / (double)n;
    }
    result = Py_BuildValue("dK", fraction, mask);
done:
    for (int k = 0; k < got; k++)
        if (k != 6)
            PyBuffer_Release(&v[k]);
    return result;
}

/* the module functions of wiping.cell._physics_loop (its module definition takes them) */
PyMethodDef patch_methods[] = {
    {"contact_patch", (PyCFunction)(void (*)(void))contact_patch, METH_FASTCALL,
     "contact_patch(efc_force, geom, efc_address, dim, pos, pair, elliptic, xpos, xmat, forces, "
     "cop, share, min_force) -> (fraction, mask): wiping.cell.patch.ContactPatch.update_python, "
     "compiled."},
    {NULL, NULL, 0, NULL},
};
