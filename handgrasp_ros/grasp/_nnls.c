/* Non-negative least squares for the grasp analysis' small dense problems, compiled.
 *
 *     min_x ||A x - b||   s.t.   x >= 0        (A: m x n, float64, row-major)
 *
 * Lawson & Hanson's active-set algorithm ("Solving Least Squares Problems", 1974, ch. 23,
 * algorithm NNLS), the one scipy.optimize.nnls implements, with each passive-set least-squares
 * subproblem solved afresh by Householder QR (simple, and cheap here: m <= ~50 rows, and the
 * passive set holds at most m columns). The
 * tolerance on the dual w = A'(b - A x) is scipy's suggested ``max(m, n) ||A||_1 eps``; a
 * column entering the passive set is rejected (its w_j set to 0 until x changes) when it is
 * numerically dependent on the passive columns or its least-squares coefficient is not
 * positive (steps 5-6 of the book's algorithm).
 *
 * scipy's compiled nnls takes ~20-100 us on the 10 x 45 problems of a 5-contact grasp; most of
 * that is its fixed cost per call, which is why this exists (see grasp/ldp.py).
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* Least squares on the passive columns idx[0..p-1] of A: z (p) minimising ||A_P z - b||.
 * Work: Q (m * p), y (m). Returns 0, or -1 when A_P is numerically rank deficient. */
static int passive_ls(const double *A, int m, int n, const double *b, const int *idx, int p, double *Q, double *y,
                      double *z) {
    if (p > m) return -1;
    for (int k = 0; k < p; ++k)
        for (int i = 0; i < m; ++i) Q[k * m + i] = A[(size_t)i * n + idx[k]];
    memcpy(y, b, sizeof(double) * (size_t)m);
    for (int k = 0; k < p; ++k) {
        double *q = Q + k * m;
        double norm = 0.0, scale = 0.0;
        for (int i = 0; i < m; ++i) scale = fmax(scale, fabs(q[i]));
        for (int i = k; i < m; ++i) norm += q[i] * q[i];
        norm = sqrt(norm);
        if (norm <= 1e3 * DBL_EPSILON * scale || scale == 0.0) return -1;
        double alpha = q[k] > 0.0 ? -norm : norm;
        double v0 = q[k] - alpha;
        /* reflector H = I - 2 v v' / (v'v), v = (v0, q[k+1..]) */
        double vv = v0 * v0;
        for (int i = k + 1; i < m; ++i) vv += q[i] * q[i];
        if (vv > 0.0) {
            for (int c = k + 1; c < p; ++c) {
                double *qc = Q + c * m;
                double s = v0 * qc[k];
                for (int i = k + 1; i < m; ++i) s += q[i] * qc[i];
                s = 2.0 * s / vv;
                qc[k] -= s * v0;
                for (int i = k + 1; i < m; ++i) qc[i] -= s * q[i];
            }
            double s = v0 * y[k];
            for (int i = k + 1; i < m; ++i) s += q[i] * y[i];
            s = 2.0 * s / vv;
            y[k] -= s * v0;
            for (int i = k + 1; i < m; ++i) y[i] -= s * q[i];
        }
        q[k] = alpha; /* R_kk */
    }
    for (int k = p - 1; k >= 0; --k) {
        double s = y[k];
        for (int c = k + 1; c < p; ++c) s -= Q[c * m + k] * z[c];
        z[k] = s / Q[k * m + k];
    }
    return 0;
}

/* w = A'(b - A x); also the residual r = b - A x */
static void dual(const double *A, int m, int n, const double *b, const double *x, double *r, double *w) {
    for (int i = 0; i < m; ++i) {
        double s = b[i];
        const double *a = A + (size_t)i * n;
        for (int j = 0; j < n; ++j) s -= a[j] * x[j];
        r[i] = s;
    }
    for (int j = 0; j < n; ++j) w[j] = 0.0;
    for (int i = 0; i < m; ++i) {
        const double *a = A + (size_t)i * n;
        double ri = r[i];
        for (int j = 0; j < n; ++j) w[j] += a[j] * ri;
    }
}

/* Returns 1 (solved), 2 (iteration limit) or -1 (out of memory); x (n) and *rnorm set.
 * Runs without the GIL: plain malloc. */
static int nnls(const double *A, int m, int n, const double *b, int maxiter, double *x, double *rnorm) {
    size_t need = (size_t)m * (size_t)(m + 1) + (size_t)m * 2 + (size_t)n * 3 + 16;
    double *work = (double *)malloc(sizeof(double) * need);
    int *ints = (int *)malloc(sizeof(int) * ((size_t)n * 3 + 4));
    if (!work || !ints) { free(work); free(ints); return -1; }
    double *Q = work, *y = Q + (size_t)m * (m + 1), *r = y + m, *w = r + m, *z = w + n;
    int *passive = ints, *idx = passive + n, *rejected = idx + n;
    double anorm = 0.0; /* ||A||_1: the largest column sum */
    for (int j = 0; j < n; ++j) {
        double s = 0.0;
        for (int i = 0; i < m; ++i) s += fabs(A[(size_t)i * n + j]);
        anorm = fmax(anorm, s);
    }
    double tol = (double)(m > n ? m : n) * anorm * DBL_EPSILON;
    for (int j = 0; j < n; ++j) { x[j] = 0.0; passive[j] = 0; rejected[j] = 0; }
    int iter = 0, info = 1, have_ls = 0;
    double lsres = 0.0; /* the passive least-squares residual at x, from its QR */
    dual(A, m, n, b, x, r, w);
    for (;;) {
        int jmax = -1;
        double wmax = tol;
        for (int j = 0; j < n; ++j)
            if (!passive[j] && !rejected[j] && w[j] > wmax) { wmax = w[j]; jmax = j; }
        if (jmax < 0) break;
        passive[jmax] = 1;
        int p = 0;
        for (int j = 0; j < n; ++j)
            if (passive[j]) idx[p++] = j;
        if (passive_ls(A, m, n, b, idx, p, Q, y, z) < 0) { passive[jmax] = 0; rejected[jmax] = 1; continue; }
        int kj = 0;
        while (idx[kj] != jmax) ++kj;
        if (!(z[kj] > 0.0)) { passive[jmax] = 0; rejected[jmax] = 1; continue; }
        for (int j = 0; j < n; ++j) rejected[j] = 0; /* x is about to change */
        /* inner loop: step back into the feasible region until every passive z is positive */
        for (;;) {
            if (++iter > maxiter) { info = 2; goto out; }
            int all_pos = 1;
            for (int k = 0; k < p; ++k)
                if (!(z[k] > 0.0)) { all_pos = 0; break; }
            if (all_pos) {
                for (int k = 0; k < p; ++k) x[idx[k]] = z[k];
                double t = 0.0;
                for (int i = p; i < m; ++i) t += y[i] * y[i];
                lsres = sqrt(t);
                have_ls = 1;
                break;
            }
            /* the longest step from x towards z that keeps x >= 0; the variable that bounds it leaves */
            double alpha = 2.0;
            int kmin = -1;
            for (int k = 0; k < p; ++k)
                if (!(z[k] > 0.0)) {
                    double xi = x[idx[k]], den = xi - z[k];
                    double a = den > 0.0 ? xi / den : 0.0;
                    if (a < alpha) { alpha = a; kmin = k; }
                }
            for (int k = 0; k < p; ++k) {
                int j = idx[k];
                x[j] += alpha * (z[k] - x[j]);
            }
            if (kmin < 0) break; /* a NaN in z: keep the feasible x */
            x[idx[kmin]] = 0.0;
            for (int k = 0; k < p; ++k)
                if (!(x[idx[k]] > 0.0)) { x[idx[k]] = 0.0; passive[idx[k]] = 0; }
            p = 0;
            for (int j = 0; j < n; ++j)
                if (passive[j]) idx[p++] = j;
            if (p == 0) { have_ls = 0; break; }
            if (passive_ls(A, m, n, b, idx, p, Q, y, z) < 0) {
                /* cannot happen for a subset of independent columns; stop where x is feasible */
                have_ls = 0;
                break;
            }
        }
        dual(A, m, n, b, x, r, w);
    }
out:
    if (info == 1 && have_ls) {
        /* as the book and scipy: the residual of the final passive least squares (exactly 0 when
         * the passive columns span R^m, where ||A x - b|| would show only round-off) */
        *rnorm = lsres;
    } else {
        dual(A, m, n, b, x, r, w);
        double s = 0.0;
        for (int i = 0; i < m; ++i) s += r[i] * r[i];
        *rnorm = sqrt(s);
    }
    free(work);
    free(ints);
    return info;
}

PyDoc_STRVAR(nnls_doc,
"nnls(A, b, maxiter, x) -> (rnorm, info)\n\n"
"min ||A x - b|| s.t. x >= 0 (Lawson-Hanson). A: (m, n) C-contiguous float64, b: (m,),\n"
"x: (n,) float64 output. info 1: solved; 2: iteration limit (x is the last feasible iterate).");

static int get_buffer(PyObject *o, Py_buffer *b, int ndim, const char *what, int writable) {
    int flags = PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | (writable ? PyBUF_WRITABLE : 0);
    if (PyObject_GetBuffer(o, b, flags) < 0) return -1;
    if (b->ndim != ndim || b->itemsize != 8 || !b->format || strcmp(b->format, "d") != 0) {
        PyErr_Format(PyExc_ValueError, "%s must be a %d-D C-contiguous float64 array", what, ndim);
        PyBuffer_Release(b);
        return -1;
    }
    return 0;
}

static PyObject *py_nnls(PyObject *self, PyObject *args) {
    (void)self;
    PyObject *ao, *bo, *xo;
    int maxiter;
    if (!PyArg_ParseTuple(args, "OOiO", &ao, &bo, &maxiter, &xo)) return NULL;
    Py_buffer A, b, x;
    if (get_buffer(ao, &A, 2, "A", 0) < 0) return NULL;
    if (get_buffer(bo, &b, 1, "b", 0) < 0) { PyBuffer_Release(&A); return NULL; }
    if (get_buffer(xo, &x, 1, "x", 1) < 0) { PyBuffer_Release(&A); PyBuffer_Release(&b); return NULL; }
    PyObject *ret = NULL;
    int m = (int)A.shape[0], n = (int)A.shape[1];
    if (b.shape[0] != m || x.shape[0] != n) {
        PyErr_SetString(PyExc_ValueError, "nnls: b must have A's rows and x A's columns");
    } else if (m < 1 || n < 1) {
        PyErr_SetString(PyExc_ValueError, "nnls: A must not be empty");
    } else {
        double rnorm = 0.0;
        int info;
        Py_BEGIN_ALLOW_THREADS
        info = nnls((const double *)A.buf, m, n, (const double *)b.buf, maxiter, (double *)x.buf, &rnorm);
        Py_END_ALLOW_THREADS
        if (info < 0) PyErr_NoMemory();
        else ret = Py_BuildValue("(di)", rnorm, info);
    }
    PyBuffer_Release(&A);
    PyBuffer_Release(&b);
    PyBuffer_Release(&x);
    return ret;
}

static PyMethodDef methods[] = {
    {"nnls", py_nnls, METH_VARARGS, nnls_doc},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "_nnls", "Compiled Lawson-Hanson NNLS for small dense problems (see grasp/ldp.py).",
    -1, methods, NULL, NULL, NULL, NULL,
};

PyMODINIT_FUNC PyInit__nnls(void) { return PyModule_Create(&module); }
