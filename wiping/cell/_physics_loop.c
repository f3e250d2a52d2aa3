/* The physics-rate part of one task tick, compiled: see wiping/cell/physics_loop.py, which
 * documents what this computes and hands over every buffer of the tick's workspace; the Python
 * methods named below (wiping.cell.loop.PythonLoop runs them) are the reference this code
 * mirrors operation by operation.
 *
 * run(noise_row, dynamics), after the IK and SetpointPair.advance of the tick:
 *
 *   1. ImpedanceReference.set_tick: the tick's reference from the two setpoints, M q̈_ref
 *   2. mj_step1; if dynamics: CartesianImpedance.update_dynamics (Λ, D, Nᵀ, D_n)
 *   3. CartesianImpedance.linearize:  J, J̇ of the TCP site; the law τ_i = Pᵀ row_i of the tick
 *   4. for i in 0 .. steps-1:         mj_step1 (i > 0); row_i = (q, q̇, qfrc_bias); ctrl = Pᵀ row_i;
 *                                     mj_step2; F/T sample i   (compute_linearized, FTSensor.record)
 *                                     and the step's watch     (wiping.cell.monitor.watch_steps)
 *   5. FTSensor.process:              the tick's wrench estimates, noise, the low-pass filter
 *   6. WipingCell._check, as a test:  returns 1 if the Python check could raise, else 0
 *   7. WipingCell._refresh:           kinematics and velocities of the state after the tick
 *
 * Nothing here knows MuJoCo's structures: its functions come as addresses (resolved by ctypes
 * from the libmujoco the mujoco package loaded), mjModel and mjData as the bindings' addresses,
 * and every array as the address of a buffer the Python side checked and keeps alive (`keep`).
 * A MuJoCo error inside a call (mju_error: it does not return) jumps back to run(), which raises
 * it as the given exception type (mujoco.FatalError; see on_mujoco_error).
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <setjmp.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifdef __FAST_MATH__
#error "the stability pre-check needs IEEE NaN and infinity: build without -ffast-math"
#endif

typedef void (*step_fn)(const void *m, void *d);
typedef void (*jac_site_fn)(const void *m, const void *d, double *jacp, double *jacr, int site);
typedef void (*jac_dot_fn)(const void *m, const void *d, double *jacp, double *jacr,
                           const double point[3], int body);
typedef void (*error_fn)(const char *msg);
typedef void (*solve_m_fn)(const void *m, void *d, double *x, const double *y, int n);
typedef void (*mul_m_fn)(const void *m, const void *d, double *res, const double *vec);

/* The enums A_* (addresses), S_* (sizes) and D_* (scalars) and the LAYOUT string, generated at
 * build time from the one declaration of the tick's memory, wiping/control/layout.py, so that a
 * buffer is added there alone (and used here); physics_loop refuses a build whose LAYOUT differs
 * from the declaration it runs with. */
#include "_physics_loop_layout.h"

/* MuJoCo's errors (mju_error, which must not return) outside a call of the Python bindings go to
 * the legacy global handler mju_user_error (the bindings set a thread-local handler of their own
 * around each of their calls, which takes precedence). This module sets on_mujoco_error there
 * once, and again if something replaced it, keeping the handler it replaced: during run() (this
 * thread's active_jump set) an error jumps back to run(), which raises it; elsewhere it goes to
 * the replaced handler, or does what MuJoCo does without one (print, exit). */
static _Thread_local jmp_buf *active_jump = NULL;
static _Thread_local char error_message[1024];
static error_fn replaced = NULL;

static void on_mujoco_error(const char *msg)
{
    if (active_jump == NULL) {
        if (replaced != NULL)
            replaced(msg);
        fprintf(stderr, "MuJoCo error: %s\n", msg ? msg : "");
        exit(EXIT_FAILURE);
    }
    strncpy(error_message, msg ? msg : "MuJoCo error", sizeof(error_message) - 1);
    error_message[sizeof(error_message) - 1] = '\0';
    longjmp(*active_jump, 1);
}

static void install_handler(error_fn *slot)
{
    if (*slot != on_mujoco_error) {
        replaced = *slot;
        *slot = on_mujoco_error;
    }
}

typedef struct {
    PyObject_HEAD
    void *a[N_ADDRESSES];
    Py_ssize_t s[N_SIZES];
    double x[N_SCALARS];
    PyObject *fatal; /* exception type of a MuJoCo error */
    PyObject *keep;  /* the objects that own the memory above */
    int ready;       /* set by a successful __init__ */
} Loop;

#define D(k) ((double *)self->a[k])

static int read_tuple(PyObject *t, Py_ssize_t n, const char *what, int as_double, void *out)
{
    if (!PyTuple_Check(t) || PyTuple_GET_SIZE(t) != n) {
        PyErr_Format(PyExc_ValueError, "%s must be a tuple of %zd items", what, n);
        return -1;
    }
    for (Py_ssize_t k = 0; k < n; k++) {
        PyObject *item = PyTuple_GET_ITEM(t, k);
        if (as_double == 2)
            ((double *)out)[k] = PyFloat_AsDouble(item);
        else if (as_double == 1)
            ((void **)out)[k] = (void *)(uintptr_t)PyLong_AsUnsignedLongLong(item);
        else
            ((Py_ssize_t *)out)[k] = PyLong_AsSsize_t(item);
        if (PyErr_Occurred())
            return -1;
    }
    return 0;
}

static int Loop_init(Loop *self, PyObject *args, PyObject *kwds)
{
    PyObject *addresses, *sizes, *scalars, *fatal, *keep;
    void *a[N_ADDRESSES];
    Py_ssize_t sz[N_SIZES];
    double x[N_SCALARS];
    (void)kwds;
    self->ready = 0;
    if (!PyArg_ParseTuple(args, "OOOOO", &addresses, &sizes, &scalars, &fatal, &keep))
        return -1;
    if (read_tuple(addresses, N_ADDRESSES, "addresses", 1, a) < 0 ||
        read_tuple(sizes, N_SIZES, "sizes", 0, sz) < 0 ||
        read_tuple(scalars, N_SCALARS, "scalars", 2, x) < 0)
        return -1;
    for (int k = 0; k < N_ADDRESSES; k++)
        if (a[k] == NULL) {
            PyErr_Format(PyExc_ValueError, "address %d is NULL", k);
            return -1;
        }
    if (sz[S_N] <= 0 || sz[S_NV] < sz[S_N] || sz[S_NV] > 64 || sz[S_STEPS] <= 0) {
        PyErr_SetString(PyExc_ValueError, "inconsistent sizes");
        return -1;
    }
    memcpy(self->a, a, sizeof(a));
    memcpy(self->s, sz, sizeof(sz));
    memcpy(self->x, x, sizeof(x));
    Py_XSETREF(self->fatal, Py_NewRef(fatal));
    Py_XSETREF(self->keep, Py_NewRef(keep));
    self->ready = 1;
    return 0;
}

static void Loop_dealloc(Loop *self)
{
    Py_XDECREF(self->fatal);
    Py_XDECREF(self->keep);
    Py_TYPE(self)->tp_free((PyObject *)self);
}

/* C (r × c) = A (r × k) · B (k × c), all row-major and contiguous. */
static void matmul(double *C, const double *A, const double *B, Py_ssize_t r, Py_ssize_t k,
                   Py_ssize_t c)
{
    for (Py_ssize_t i = 0; i < r; i++) {
        double *ci = C + i * c;
        for (Py_ssize_t j = 0; j < c; j++)
            ci[j] = 0.0;
        for (Py_ssize_t l = 0; l < k; l++) {
            const double a = A[i * k + l];
            const double *bl = B + l * c;
            for (Py_ssize_t j = 0; j < c; j++)
                ci[j] += a * bl[j];
        }
    }
}

static void gather(double *out, const double *span, const Py_ssize_t *index, Py_ssize_t count)
{
    for (Py_ssize_t k = 0; k < count; k++)
        out[k] = span[index[k]];
}

/* ImpedanceReference.set_tick: refv = c₀ ∘ v[j₀] + c₁ ∘ v[j₁] of the setpoints' vector v, then
 * τ_ff = B q̇_ref + M q̈_ref (mj_mulM of the state before this tick's first step). */
static void set_tick(Loop *self)
{
    const Py_ssize_t r = self->s[S_NREF], n = self->s[S_N];
    const double *v = D(A_STACKED), *c = D(A_TICK_COEF);
    const Py_ssize_t *j = (const Py_ssize_t *)self->a[A_TICK_INDEX];
    double *refv = D(A_REFV);
    for (Py_ssize_t k = 0; k < r; k++)
        refv[k] = v[j[k]] * c[k] + v[j[r + k]] * c[r + k];
    if (self->s[S_FEEDFORWARD]) {
        double *mqdd = D(A_MQDD), *tff = D(A_BIG) + 2 * n * n; /* τ_ff: row 2n of the stack */
        const double *bqd = D(A_BQD);
        ((mul_m_fn)self->a[A_MJ_MULM])(self->a[A_MODEL], self->a[A_DATA], mqdd, D(A_QDD));
        for (Py_ssize_t k = 0; k < n; k++)
            tff[k] = bqd[k] + mqdd[k];
    }
}

/* out = a⁻¹ (6 × 6), Gauss-Jordan with partial pivoting (_linalg.c) */
void wiping_inverse6(const double *a, double *out);

/* CartesianImpedance.update_dynamics with the dynamic projector (its docstring has the math). */
static void update_dynamics(Loop *self)
{
    const Py_ssize_t n = self->s[S_N], nv = self->s[S_NV];
    const void *m = self->a[A_MODEL];
    void *d = self->a[A_DATA];
    double *JdJ = D(A_JDJ), *X = D(A_X_MINV), *A = D(A_A6), *Lam = D(A_LAM), *Dd = D(A_D6);
    double *Y = D(A_Y), *N = D(A_N_T), *G = D(A_G), *coef = D(A_COEF), *BIG = D(A_BIG);
    double *QN = D(A_QN), *kndn = D(A_KNDN), *mfull = D(A_MFULL);
    const double *J = JdJ + 6 * nv, *d_scale = D(A_D_SCALE), h = self->x[D_H];
    ((jac_site_fn)self->a[A_MJ_JACSITE])(m, d, JdJ + 6 * nv, JdJ + 9 * nv, (int)self->s[S_SITE]);
    ((solve_m_fn)self->a[A_MJ_SOLVEM])(m, d, X, J, 6); /* rows of J M⁻¹ */
    for (int i = 0; i < 6; i++)
        for (int k = 0; k < 6; k++) {
            double sum = 0.0;
            for (Py_ssize_t v = 0; v < nv; v++)
                sum += X[i * nv + v] * J[k * nv + v];
            A[i * 6 + k] = sum;
        }
    for (int i = 0; i < 6; i++)
        A[i * 7] += self->x[D_REG];
    wiping_inverse6(A, Lam);
    for (int j = 0; j < 6; j++) {
        Dd[j] = sqrt(Lam[j * 7]) * d_scale[j]; /* D = 2 ζ √K √Λ_ii */
        G[j * 12 + 6 + j] = -Dd[j];
        coef[j * 2 + 1] = Dd[j] * -h;
        coef[(6 + j) * 2 + 1] = -Dd[j];
    }
    matmul(Y, Lam, X, 6, 6, nv);
    for (Py_ssize_t a = 0; a < n; a++) /* Nᵀ's arm block: I − Jᵀ Λ J M⁻¹ */
        for (Py_ssize_t b = 0; b < n; b++) {
            double sum = 0.0;
            for (int k = 0; k < 6; k++)
                sum += J[k * nv + a] * Y[k * nv + b];
            N[a * n + b] = (double)(a == b) - sum;
        }
    double e[64], col[64]; /* M e_i: the diagonal of M, exactly (nv <= 64 is checked) */
    for (Py_ssize_t v = 0; v < nv; v++)
        e[v] = 0.0;
    for (Py_ssize_t i = 0; i < n; i++) {
        e[i] = 1.0;
        ((mul_m_fn)self->a[A_MJ_MULM])(m, d, col, e);
        e[i] = 0.0;
        mfull[i * nv + i] = col[i];
        kndn[n + i] = sqrt(col[i]) * self->x[D_DN_SCALE]; /* −D_n */
    }
    for (Py_ssize_t a = 0; a < 2; a++) /* Gᵀ rows (Nᵀ K_n)ᵀ, (−Nᵀ D_n)ᵀ and their signed copy */
        for (Py_ssize_t r = 0; r < n; r++)
            for (Py_ssize_t c = 0; c < n; c++) {
                const double g = N[c * n + r] * kndn[a * n + r];
                BIG[(a * n + r) * n + c] = g;
                QN[(a * n + r) * (6 + n) + 6 + c] = a ? g : -g;
            }
}

/* CartesianImpedance.linearize (its docstring has the math; the comments name its buffers). */
static void linearize(Loop *self)
{
    const Py_ssize_t n = self->s[S_N], nv = self->s[S_NV], g0 = 2 * n + 1;
    const double h = self->x[D_H];
    double *JdJ = D(A_JDJ), *BIG = D(A_BIG), *QN = D(A_QN), *PT = D(A_PT);
    double *ev2 = D(A_EV2), *Uext = D(A_UEXT), *F = D(A_F);
    const double *coef = D(A_COEF), *row0 = D(A_ROWS);
    ((jac_site_fn)self->a[A_MJ_JACSITE])(self->a[A_MODEL], self->a[A_DATA], JdJ + 6 * nv,
                                       JdJ + 9 * nv, (int)self->s[S_SITE]);
    ((jac_dot_fn)self->a[A_MJ_JACDOT])(self->a[A_MODEL], self->a[A_DATA], JdJ, JdJ + 3 * nv,
                                     D(A_XPOS), (int)self->s[S_BODY]);
    double *JdJ_n = BIG + g0 * n; /* [J̇; J] (arm columns), rows g0 .. g0 + 11 of BIG */
    for (Py_ssize_t r = 0; r < 12; r++)
        memcpy(JdJ_n + r * n, JdJ + r * nv, (size_t)n * sizeof(double));
    gather(D(A_ROWS), (const double *)self->a[A_SPAN_LAW], (const Py_ssize_t *)self->a[A_INDEX_LAW],
           self->s[S_N_IN]); /* _read_row0 */
    /* Q3 = Jn3 ∘ negKD3: QN[a n + c, j] = J[j, c] (−K_j, −D_j)[a] */
    const Py_ssize_t qn_cols = 6 + n;
    for (Py_ssize_t j = 0; j < 6; j++)
        for (Py_ssize_t a = 0; a < 2; a++)
            for (Py_ssize_t c = 0; c < n; c++)
                QN[(a * n + c) * qn_cols + j] = JdJ_n[(6 + j) * n + c] * coef[(6 + j) * 2 + a];
    matmul(PT, QN, JdJ_n + 6 * n, 2 * n, qn_cols, n); /* [Aᵀ; Bᵀ] = QN [J; I] */
    const double *x_ref = D(A_X_REF), *xpos = D(A_XPOS);
    for (int k = 0; k < 3; k++)
        ev2[k] = x_ref[k] - xpos[k];
    matmul(ev2 + 3, D(A_MROT), D(A_XMAT), 3, 9, 1); /* the orientation error */
    double *u = Uext + g0 + 6;
    matmul(u, D(A_G), ev2, 6, 12, 1); /* K e0 + D ẋ_ref */
    double V2[24], W2[24];            /* [J̇; J] [q0, q̇0] and its product with Coef (12 × 2) */
    for (Py_ssize_t r = 0; r < 12; r++) {
        double sq = 0.0, sqd = 0.0;
        for (Py_ssize_t c = 0; c < n; c++) {
            sq += JdJ_n[r * n + c] * row0[c];
            sqd += JdJ_n[r * n + c] * row0[n + c];
        }
        V2[2 * r] = sq;
        V2[2 * r + 1] = sqd;
    }
    for (int k = 0; k < 24; k++)
        W2[k] = V2[k] * coef[k];
    double *hF = Uext + (g0 + 12) + g0, *c1J = Uext + (g0 + 12) + g0 + 6;
    const double *Kdx6 = D(A_KDX6);
    for (int j = 0; j < 6; j++) {
        F[j] = u[j] + W2[2 * (6 + j) + 1]; /* F0 = u − D J q̇0 */
        hF[j] = F[j] * h;
        c1J[j] = Kdx6[j] + W2[2 * j + 1]; /* K (Δx, 0) − h D J̇ q̇0 */
        u[j] -= W2[2 * (6 + j)];          /* + K J q0 */
    }
    matmul(PT + 3 * n * n, Uext, BIG, 2, g0 + 12, n); /* [c0; c1] = Uext [Gᵀ; J̇; J] */
}

/* monitor.watch_steps of physics step i: max_k |q̇_k| / q̇max_k of the arm, its k (the first, or
 * the first NaN, as numpy's max, argmax), 1 if a ctrl the law wrote is on or outside its range. */
static void watch_step(Loop *self, Py_ssize_t i)
{
    const double *qv = D(A_QVEL), *inv = D(A_QD_MAX_INV), *u = D(A_CTRL), *lh = D(A_CTRL_RANGE);
    double *out = D(A_WATCH) + 3 * i, peak = 0.0, joint = 0.0, saturated = 0.0;
    for (Py_ssize_t k = 0; k < self->s[S_N]; k++) {
        const double r = fabs(qv[k] * inv[k]);
        if (r > peak || (isnan(r) && !isnan(peak)))
            peak = r, joint = (double)k;
        if (u[k] <= lh[2 * k] || u[k] >= lh[2 * k + 1])
            saturated = 1.0;
    }
    out[0] = peak, out[1] = joint, out[2] = saturated;
}

/* FTSensor.process of the tick's samples (noise rows from noise_row on). */
static void process(Loop *self, Py_ssize_t steps, Py_ssize_t noise_row)
{
    const Py_ssize_t ns = self->s[S_NS];
    double *Z = D(A_Z), *est = Z + ns * 6, *rec = D(A_REC);
    matmul(est, rec, D(A_MEST), steps, 16, 6);
    if (self->s[S_NOISY]) {
        const double *noise = D(A_NOISE) + noise_row * 6;
        for (Py_ssize_t k = 0; k < steps * 6; k++)
            est[k] -= noise[k];
    }
    const double *last = est + (steps - 1) * 6;
    memcpy(D(A_RAW), last, 6 * sizeof(double));
    memcpy(D(A_XMAT9), rec + (steps - 1) * 16 + 6, 9 * sizeof(double));
    if (ns) {
        double *out = D(A_OUT);
        matmul(out, D(A_FILTER), Z, ns + 1, ns + steps, 6);
        memcpy(Z, out, (size_t)(ns * 6) * sizeof(double));
        memcpy(D(A_WRENCH), out + ns * 6, 6 * sizeof(double));
    } else {
        memcpy(D(A_WRENCH), last, 6 * sizeof(double));
    }
}

/* 1 where WipingCell._check could raise: a MuJoCo warning, a non-finite velocity, a measured
 * force above the limit (or a NaN); the Python check then decides and words it. */
static int suspect(const Loop *self)
{
    const char *w = (const char *)self->a[A_WARNINGS];
    for (Py_ssize_t k = 0; k < self->s[S_NWARNING]; k++)
        if (*(const int *)(w + k * self->s[S_WARNING_STRIDE]))
            return 1;
    const double *qv = D(A_QVEL);
    double s = 0.0;
    for (Py_ssize_t k = 0; k < self->s[S_NV]; k++)
        s += qv[k] * qv[k];
    if (!isfinite(s))
        return 1;
    const double *f = D(A_RAW);
    const double ff = f[0] * f[0] + f[1] * f[1] + f[2] * f[2];
    return !(ff <= self->x[D_FORCE_LIMIT_SQ] * (1.0 - 1e-9));
}

static PyObject *Loop_run(Loop *self, PyObject *const *args, Py_ssize_t nargs)
{
    if (!self->ready) {
        PyErr_SetString(PyExc_RuntimeError, "the loop was not initialised");
        return NULL;
    }
    if (nargs != 2) {
        PyErr_SetString(PyExc_TypeError, "run(noise_row, dynamics) takes 2 arguments");
        return NULL;
    }
    const Py_ssize_t noise_row = PyLong_AsSsize_t(args[0]);
    if (noise_row == -1 && PyErr_Occurred())
        return NULL;
    const int dynamics = PyObject_IsTrue(args[1]);
    if (dynamics < 0)
        return NULL;
    const Py_ssize_t steps = self->s[S_STEPS];
    if (noise_row < 0 || noise_row + steps > self->s[S_NOISE_ROWS]) {
        PyErr_Format(PyExc_ValueError, "noise_row must be in [0, %zd], got %zd",
                     self->s[S_NOISE_ROWS] - steps, noise_row);
        return NULL;
    }
    jmp_buf jump;
    jmp_buf *const outer = active_jump;
    install_handler((error_fn *)self->a[A_MJU_USER_ERROR]);
    active_jump = &jump;
    if (setjmp(jump)) {
        active_jump = outer;
        if (!PyErr_Occurred()) /* a Python callback's own exception is kept, as the bindings do */
            PyErr_SetString(self->fatal, error_message);
        return NULL;
    }
    const void *m = self->a[A_MODEL];
    void *d = self->a[A_DATA];
    const step_fn step1 = (step_fn)self->a[A_MJ_STEP1], step2 = (step_fn)self->a[A_MJ_STEP2];
    const Py_ssize_t row_len = 3 * self->s[S_N] + 2;
    set_tick(self);
    step1(m, d);
    if (dynamics)
        update_dynamics(self);
    linearize(self);
    for (Py_ssize_t i = 0; i < steps; i++) {
        double *row = D(A_ROWS) + i * row_len;
        if (i) {
            step1(m, d);
            gather(row, (const double *)self->a[A_SPAN_LAW],
                   (const Py_ssize_t *)self->a[A_INDEX_LAW], self->s[S_N_IN]);
        }
        matmul(D(A_CTRL), row, D(A_PT), 1, row_len, self->s[S_N]);
        step2(m, d);
        gather(D(A_REC) + i * 16, (const double *)self->a[A_SPAN_REC],
               (const Py_ssize_t *)self->a[A_INDEX_REC], self->s[S_N_REC]);
        watch_step(self, i);
    }
    process(self, steps, noise_row);
    const int flag = suspect(self);
    ((step_fn)self->a[A_MJ_KINEMATICS])(m, d); /* WipingCell._refresh */
    ((step_fn)self->a[A_MJ_COMPOS])(m, d);
    ((step_fn)self->a[A_MJ_COMVEL])(m, d);
    active_jump = outer;
    return PyLong_FromLong(flag);
}

static PyMethodDef Loop_methods[] = {
    {"run", (PyCFunction)(void (*)(void))Loop_run, METH_FASTCALL,
     "run(noise_row, dynamics) -> int: one tick after its IK and setpoint (see "
     "wiping.cell.physics_loop); 1 when the stability check could fail."},
    {NULL, NULL, 0, NULL},
};

extern PyMethodDef patch_methods[]; /* the module's functions: contact_patch (_contact_patch.c) */

static PyTypeObject LoopType = {
    PyVarObject_HEAD_INIT(NULL, 0).tp_name = "wiping.cell._physics_loop.Loop",
    .tp_basicsize = sizeof(Loop),
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_doc = "The compiled physics steps of a task tick (see wiping.cell.physics_loop).",
    .tp_new = PyType_GenericNew,
    .tp_init = (initproc)Loop_init,
    .tp_dealloc = (destructor)Loop_dealloc,
    .tp_methods = Loop_methods,
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT,
    .m_name = "_physics_loop",
    .m_doc = "The compiled physics steps of a task tick (see wiping.cell.physics_loop).",
    .m_size = -1,
    .m_methods = patch_methods,
};

PyMODINIT_FUNC PyInit__physics_loop(void)
{
    PyObject *mod = PyModule_Create(&module);
    if (mod == NULL)
        return NULL;
    if (PyModule_AddType(mod, &LoopType) < 0) { /* readies the type, adds it as "Loop" */
        Py_DECREF(mod);
        return NULL;
    }
    PyModule_AddStringConstant(mod, "LAYOUT", LAYOUT);
    PyModule_AddIntConstant(mod, "N_ADDRESSES", N_ADDRESSES);
    PyModule_AddIntConstant(mod, "N_SIZES", N_SIZES);
    PyModule_AddIntConstant(mod, "N_SCALARS", N_SCALARS);
    return mod;
}
