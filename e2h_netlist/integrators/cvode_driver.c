/* cvode_driver.c: SUNDIALS CVODE (BDF, Newton, direct linear solver, analytic Jacobian)
   driven by a compiled right-hand side, with no Python call per solver step.

   The circuit's functions come in as pointers (the C backend's library):
     void rhs(double t, const double *y, const double *c, double *dydt);
     void jac(double t, const double *y, const double *c, double *values);
   where values are the Jacobian entries in coordinate form (rows, cols), the order of
   Program.jac_rows / jac_cols.

   No SUNDIALS header is needed: the few prototypes used are declared below, for the
   SUNDIALS 7 ABI with double precision and an index type chosen at build time
   (-DE2H_SUNINDEX=int or long long: scikit-sundae's build uses int). The SUNDIALS shared
   libraries must be loaded (RTLD_GLOBAL) before this library. The sparse solver's
   functions are looked up with dlsym only when a sparse run asks for them, so that other
   runs never load SuperLU_MT (and the BLAS and OpenMP runtime it pulls in).

   Non-smooth inputs (see docs/events.md):
     void g(double t, const double *y, const double *c, double *out);
   gives the circuit's switching functions (a valve's pressure across, a `where` condition's
   two sides' difference ...): CVODE's rootfinding locates each sign change and the run
   stops there, so no step straddles a switch of the right-hand side.
   Breakpoints known in advance (table knots, `t % T` wraps, switches on time alone) are
   CVODE stop times: no step straddles one. Where the right-hand side may jump there, the
   run is restarted likewise; at a mere kink (a knot of a piecewise-linear table: the
   right-hand side is continuous, its slope is not) CVODE goes on from the stop with its
   history, whose error test sees the kink, rather than climbing from order one again. At a
   located switch it restarts (continuing there, CVODE may find the same root at and very
   near the stop again and refuse to go on). A switching function that
   changes sign CHATTER_ROOTS times in a row within a time span of chatter_span (a valve
   chattering about a sliding state) is masked (held at +1) until the next restart at a breakpoint:
   the solver then steps over that switch with its error control, as without events, and
   the run goes on; the masked switches are counted. (A restart at a breakpoint unmasks.)
   If the solver cannot get past it either (CRAWL_STEPS steps that stay within chatter_span
   of the time it was masked at: a sliding state, which no step-by-step integrator of the
   switched equations crosses), the run ends with E2H_SLIDING and the switch's index in the
   stats, rather than crawling on without end.

   The failure checks (every state and output finite, the listed outputs positive or
   above their bounds) run here at every solver step on one buffer of outputs, so that a run's
   memory is what it returns: the states at the output times (and at the steps only when
   asked for), never the outputs of every step.

   Linear solvers: dense LU; band LU, with the states reordered (perm) so that the
   Jacobian's band is narrow (a small circuit's Jacobian is sparse, and the solves with
   its LU factors are what CVODE spends most of its time in); or SuperLU_MT. */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <float.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifndef E2H_SUNINDEX
#define E2H_SUNINDEX int
#endif

/* --- the SUNDIALS 7 API used here ---------------------------------------------------- */
typedef double sunrealtype;
typedef E2H_SUNINDEX sunindextype;
typedef int SUNComm;
typedef int SUNErrCode;
typedef struct _SUNContext *SUNContext;
typedef struct _generic_N_Vector *N_Vector;
typedef struct _generic_SUNMatrix *SUNMatrix;
typedef struct _generic_SUNLinearSolver *SUNLinearSolver;
typedef int (*CVRhsFn)(sunrealtype t, N_Vector y, N_Vector ydot, void *user_data);
typedef int (*CVRootFn)(sunrealtype t, N_Vector y, sunrealtype *gout, void *user_data);
typedef int (*CVLsJacFn)(sunrealtype t, N_Vector y, N_Vector fy, SUNMatrix Jac,
                         void *user_data, N_Vector tmp1, N_Vector tmp2, N_Vector tmp3);
typedef void (*SUNErrHandlerFn)(int line, const char *func, const char *file, const char *msg,
                                SUNErrCode err_code, void *err_user_data, SUNContext sunctx);

#define CV_BDF 2
#define CV_ONE_STEP 2
#define CV_TSTOP_RETURN 1
#define CV_ROOT_RETURN 2
#define CSC_MAT 0

SUNErrCode SUNContext_Create(SUNComm comm, SUNContext *ctx);
SUNErrCode SUNContext_Free(SUNContext *ctx);
SUNErrCode SUNContext_ClearErrHandlers(SUNContext ctx);
SUNErrCode SUNContext_PushErrHandler(SUNContext ctx, SUNErrHandlerFn fn, void *data);
typedef struct SUNLogger_ *SUNLogger;
SUNErrCode SUNContext_GetLogger(SUNContext ctx, SUNLogger *logger);
SUNErrCode SUNLogger_SetWarningFilename(SUNLogger logger, const char *name);
N_Vector N_VNew_Serial(sunindextype length, SUNContext ctx);
sunrealtype *N_VGetArrayPointer(N_Vector v);
void N_VDestroy(N_Vector v);
SUNMatrix SUNDenseMatrix(sunindextype m, sunindextype n, SUNContext ctx);
sunrealtype *SUNDenseMatrix_Data(SUNMatrix a);
SUNLinearSolver SUNLinSol_Dense(N_Vector y, SUNMatrix a, SUNContext ctx);
SUNMatrix SUNBandMatrix(sunindextype n, sunindextype mu, sunindextype ml, SUNContext ctx);
sunrealtype *SUNBandMatrix_Data(SUNMatrix a);
sunrealtype *SUNBandMatrix_Column(SUNMatrix a, sunindextype j);
sunindextype SUNBandMatrix_LData(SUNMatrix a);
SUNLinearSolver SUNLinSol_Band(N_Vector y, SUNMatrix a, SUNContext ctx);
void SUNMatDestroy(SUNMatrix a);
SUNErrCode SUNLinSolFree(SUNLinearSolver s);
/* sparse, through dlsym */
typedef SUNMatrix (*SparseMatrixFn)(sunindextype m, sunindextype n, sunindextype nnz,
                                    int sparsetype, SUNContext ctx);
typedef SUNLinearSolver (*SuperLUMTFn)(N_Vector y, SUNMatrix a, int threads, SUNContext ctx);
typedef sunrealtype *(*SparseDataFn)(SUNMatrix a);
typedef sunindextype *(*SparseIndexFn)(SUNMatrix a);

void *CVodeCreate(int lmm, SUNContext ctx);
int CVodeInit(void *mem, CVRhsFn f, sunrealtype t0, N_Vector y0);
int CVodeReInit(void *mem, sunrealtype t0, N_Vector y0);
int CVodeSStolerances(void *mem, sunrealtype rtol, sunrealtype atol);
int CVodeSetUserData(void *mem, void *data);
int CVodeSetMaxStep(void *mem, sunrealtype hmax);
int CVodeSetMaxNumSteps(void *mem, long mxsteps);
int CVodeSetMaxHnilWarns(void *mem, int mxhnil);
int CVodeSetStopTime(void *mem, sunrealtype tstop);
int CVodeSetMaxOrd(void *mem, int maxord);
int CVodeGetLastOrder(void *mem, int *q);
int CVodeGetLastStep(void *mem, sunrealtype *h);
int CVodeGetErrWeights(void *mem, N_Vector w);
int CVodeRootInit(void *mem, int nrtfn, CVRootFn g);
int CVodeGetRootInfo(void *mem, int *rootsfound);
int CVodeSetNoInactiveRootWarn(void *mem);
int CVodeGetNumGEvals(void *mem, long *n);
int CVodeSetLinearSolver(void *mem, SUNLinearSolver ls, SUNMatrix a);
int CVodeSetJacFn(void *mem, CVLsJacFn jac);
int CVode(void *mem, sunrealtype tout, N_Vector yout, sunrealtype *tret, int itask);
int CVodeGetDky(void *mem, sunrealtype t, int k, N_Vector dky);
int CVodeGetNumSteps(void *mem, long *n);
int CVodeGetNumRhsEvals(void *mem, long *n);
int CVodeGetNumJacEvals(void *mem, long *n);
int CVodeGetNumLinSolvSetups(void *mem, long *n);
int CVodeGetNumErrTestFails(void *mem, long *n);
int CVodeGetNumNonlinSolvConvFails(void *mem, long *n);
void CVodeFree(void **mem);

/* --- the driver ------------------------------------------------------------------------ */
typedef void (*e2h_rhs_fn)(double t, const double *y, const double *c, double *dydt);
typedef void (*e2h_jac_fn)(double t, const double *y, const double *c, double *values);

enum { E2H_DENSE = 0, E2H_SPARSE = 1, E2H_BAND = 2 };
/* e2h_cvode_advance's own returns, beside CVODE's negative flags */
enum { E2H_FULL = 0, E2H_DONE = 1, E2H_VIOLATION = 3, E2H_SLIDING = 4 };
#define CHATTER_ROOTS 8  /* sign changes in a row, each within chatter_span of the last */
#define CRAWL_STEPS 2000 /* steps after a chattering switch that may stay within its span */
#define NUDGE_ULPS 8     /* a restart at a breakpoint starts this many ulps past it */
#define E2H_PHASES 32    /* phase points a period at which a trial is compared */
#define TRIAL_SLACK 0.03 /* a trial gives up once this fraction of a period's cost behind */
#define TRIAL_EARLY 0.07 /* ... or this much in its first EARLY_PHASES phase points */
#define EARLY_PHASES 4
#define TRIAL_WIN 0.9    /* a trial wins when its period costs at most this fraction */
#define BEAT_HIGH_WIN 0.5 /* ... the high orders' trial against order 2 from beat to beat */
#define LOW_ORDER 2      /* the A-stable cap a trial tries */
#define GUESS_LIMIT 4.0  /* no trial of order 2 where it is guessed this many times dearer */
#define BDF2_ERROR (2.0 / 9.0) /* BDF2's error constant: h^3 y''' 2/9 */
#define STEP_BIAS 6.0    /* CVODE's safety factor on the error when it chooses a step */

typedef struct {
    int n, nnz, kind, initialised;
    e2h_rhs_fn rhs;
    e2h_jac_fn jac;
    double *c;         /* the run-time constants, copied */
    int *perm;         /* CVODE's state k is the circuit's state perm[k] (NULL: the same) */
    double *ybuf, *dbuf; /* the circuit's order, for the calls through perm */
    double *bad_y, bad_t; /* the last point where the right-hand side was not finite */
    int bad;
    int *pos;          /* where each coordinate entry goes in the matrix data */
    long data_len;     /* doubles of the matrix data (dense and band) */
    sunindextype *csc_rows, *csc_colptr;
    int csc_nnz;
    double *values;    /* Jacobian values, in coordinate order */
    SparseDataFn sparse_data;
    SparseIndexFn sparse_rows, sparse_colptr;
    /* switching functions */
    int n_roots;
    e2h_rhs_fn g;
    int *masked, *burst, *found;
    double *last_root;
    double chatter_span;
    int chattering;    /* the switch masked last (-1: none) ... */
    double crawl_from; /* ... the time it was masked at, and the steps since then */
    long crawl_steps, max_steps, steps_since_progress;
    long n_root_stops, n_chatter, n_breaks_hit;
    long earlier[7];
    long n_restarts;   /* the stops where the right-hand side jumped: restarts */   /* the counts of the run's pieces before the current one */
    /* breakpoints of the current run, increasing; next: the first not yet reached */
    double *breaks;
    int *jumps;        /* restart at breaks[k] (1) or only stop there (0) */
    int n_breaks, next_break;
    double t_stop;
    /* checks */
    e2h_rhs_fn outputs;
    int n_out, n_positive, n_bounded;
    int *positive, *bounded;
    double *minimum;
    double *obuf;
    SUNContext ctx;
    void *mem;
    N_Vector y, work;
    SUNMatrix a;
    SUNLinearSolver ls;
    char message[512];
    /* the choice of the highest order (see choose_order) */
    int order_auto, q_high;
    int low;           /* capped at LOW_ORDER now */
    int trial;         /* the current period tries the other cap */
    int order_down;    /* the cap fell below CVODE's order: restart after this step */
    double period, period_start, period_end;
    long period_index, next_trial, backoff;
    double cost_start;               /* the run's cost at the current period's start */
    double last[E2H_PHASES + 1];     /* the incumbent's last whole period: its cost up to
                                        each phase point k / E2H_PHASES */
    double now_cost[E2H_PHASES + 1]; /* the same, of the current period */
    int phase_next, have_last;
    long n_trials, low_periods;
    double guess, guess_ratio; /* order 2's steps a period, guessed from the high orders' */
    double win;                /* the fraction a trial wins at: TRIAL_WIN, or BEAT_HIGH_WIN */
    long steps_start;          /* the run's steps at the current period's start */
    N_Vector dky, ewt;
} e2h_cvode;
static void on_error(int line, const char *func, const char *file, const char *msg,
                     SUNErrCode code, void *data, SUNContext ctx)
{
    (void)line; (void)file; (void)ctx;
    e2h_cvode *h = (e2h_cvode *)data;
    snprintf(h->message, sizeof h->message, "%s (%s, code %d)", msg ? msg : "error",
             func ? func : "?", (int)code);
}

static int finite_all(const double *v, int n)
{
    for (int i = 0; i < n; ++i)
        if (!isfinite(v[i])) return 0;
    return 1;
}

/* CVODE's order -> the circuit's: y[perm[k]] = z[k] */
static const double *to_circuit(const e2h_cvode *h, const double *z, double *y)
{
    if (!h->perm) return z;
    for (int k = 0; k < h->n; ++k) y[h->perm[k]] = z[k];
    return y;
}

static void copy_out(const e2h_cvode *h, const double *z, double *y)
{
    if (!h->perm) memcpy(y, z, sizeof(double) * (size_t)h->n);
    else for (int k = 0; k < h->n; ++k) y[h->perm[k]] = z[k];
}

/* A non-finite derivative is a recoverable failure: CVODE retries with a smaller step.
   The point is kept (a finite state only), to tell where the equations failed if the run
   cannot get past it. */
static int rhs_wrapper(sunrealtype t, N_Vector z, N_Vector zdot, void *data)
{
    e2h_cvode *h = (e2h_cvode *)data;
    double *out = N_VGetArrayPointer(zdot);
    if (!h->perm) {
        h->rhs(t, N_VGetArrayPointer(z), h->c, out);
    } else {
        h->rhs(t, to_circuit(h, N_VGetArrayPointer(z), h->ybuf), h->c, h->dbuf);
        for (int k = 0; k < h->n; ++k) out[k] = h->dbuf[h->perm[k]];
    }
    if (finite_all(out, h->n)) return 0;
    if (isfinite(t) && finite_all(N_VGetArrayPointer(z), h->n)) {
        h->bad = 1;
        h->bad_t = t;
        copy_out(h, N_VGetArrayPointer(z), h->bad_y);
    }
    return 1;
}

static int jac_wrapper(sunrealtype t, N_Vector z, N_Vector fz, SUNMatrix jm, void *data,
                       N_Vector t1, N_Vector t2, N_Vector t3)
{
    (void)fz; (void)t1; (void)t2; (void)t3;
    e2h_cvode *h = (e2h_cvode *)data;
    h->jac(t, to_circuit(h, N_VGetArrayPointer(z), h->ybuf), h->c, h->values);
    if (!finite_all(h->values, h->nnz)) return 1;
    double *d;
    if (h->kind == E2H_SPARSE) {
        /* CVODE may have copied another pattern into this matrix: set ours every time */
        d = h->sparse_data(jm);
        memcpy(h->sparse_rows(jm), h->csc_rows, sizeof(sunindextype) * (size_t)h->csc_nnz);
        memcpy(h->sparse_colptr(jm), h->csc_colptr, sizeof(sunindextype) * (size_t)(h->n + 1));
        memset(d, 0, sizeof(double) * (size_t)h->csc_nnz);
    } else {
        d = h->kind == E2H_BAND ? SUNBandMatrix_Data(jm) : SUNDenseMatrix_Data(jm);
        memset(d, 0, sizeof(double) * (size_t)h->data_len);
    }
    for (int k = 0; k < h->nnz; ++k) d[h->pos[k]] = h->values[k];
    return 0;
}

/* The switching functions, a masked one held at +1 (it never changes sign). */
static int root_wrapper(sunrealtype t, N_Vector z, sunrealtype *gout, void *data)
{
    e2h_cvode *h = (e2h_cvode *)data;
    h->g(t, to_circuit(h, N_VGetArrayPointer(z), h->ybuf), h->c, gout);
    for (int i = 0; i < h->n_roots; ++i)
        if (h->masked[i] || !isfinite(gout[i])) gout[i] = 1.0;
    return 0;
}

void e2h_cvode_free(e2h_cvode *h)
{
    if (!h) return;
    if (h->mem) CVodeFree(&h->mem);
    if (h->ls) SUNLinSolFree(h->ls);
    if (h->a) SUNMatDestroy(h->a);
    if (h->y) N_VDestroy(h->y);
    if (h->work) N_VDestroy(h->work);
    if (h->dky) N_VDestroy(h->dky);
    if (h->ewt) N_VDestroy(h->ewt);
    if (h->ctx) SUNContext_Free(&h->ctx);
    free(h->c); free(h->pos); free(h->perm); free(h->ybuf); free(h->dbuf); free(h->bad_y);
    free(h->csc_rows); free(h->csc_colptr);
    free(h->values);
    free(h->masked); free(h->burst); free(h->found); free(h->last_root);
    free(h->breaks); free(h->jumps); free(h->positive); free(h->bounded); free(h->minimum);
    free(h->obuf);
    free(h);
}

const char *e2h_cvode_message(const e2h_cvode *h) { return h->message; }

/* A solver for one circuit: n states, nc constants, nnz Jacobian entries at (rows, cols),
   in CVODE's order of the states (perm: CVODE's state k is the circuit's state perm[k];
   NULL: the same order). kind: E2H_DENSE; E2H_BAND with mu, ml the upper and lower
   bandwidths; E2H_SPARSE (SuperLU_MT, `threads` threads) with the CSC pattern csc_rows,
   csc_colptr (csc_nnz entries; it must hold the whole diagonal, as CVODE forms I - gamma J
   in place) and csc_pos, where each coordinate entry goes in it. n_roots switching
   functions g (none: 0, NULL). NULL on failure, with the reason in `why`. */
e2h_cvode *e2h_cvode_new(int n, int nc, e2h_rhs_fn rhs, e2h_jac_fn jac, int nnz,
                         const int *rows, const int *cols, const int *perm, int kind,
                         int mu, int ml, int csc_nnz, const int *csc_rows,
                         const int *csc_colptr, const int *csc_pos, int threads,
                         int n_roots, e2h_rhs_fn g, char *why, int why_len)
{
    size_t one = 1;
    e2h_cvode *h = calloc(1, sizeof *h);
    if (!h) { snprintf(why, (size_t)why_len, "out of memory"); return NULL; }
    h->n = n; h->nnz = nnz; h->kind = kind; h->rhs = rhs; h->jac = jac;
    h->n_roots = g ? n_roots : 0; h->g = g;
    h->c = calloc(nc > 0 ? (size_t)nc : one, sizeof(double));
    h->values = calloc(nnz > 0 ? (size_t)nnz : one, sizeof(double));
    h->pos = calloc(nnz > 0 ? (size_t)nnz : one, sizeof(int));
    h->masked = calloc(h->n_roots > 0 ? (size_t)h->n_roots : one, sizeof(int));
    h->burst = calloc(h->n_roots > 0 ? (size_t)h->n_roots : one, sizeof(int));
    h->found = calloc(h->n_roots > 0 ? (size_t)h->n_roots : one, sizeof(int));
    h->last_root = calloc(h->n_roots > 0 ? (size_t)h->n_roots : one, sizeof(double));
    h->ybuf = malloc(sizeof(double) * (size_t)(n > 0 ? n : 1));
    h->bad_y = malloc(sizeof(double) * (size_t)(n > 0 ? n : 1));
    if (!h->bad_y || !h->c || !h->values || !h->pos || !h->masked || !h->burst || !h->found
        || !h->last_root || !h->ybuf) goto no_memory;
    if (perm) {
        h->perm = malloc(sizeof(int) * (size_t)n);
        h->dbuf = malloc(sizeof(double) * (size_t)n);
        if (!h->perm || !h->dbuf) goto no_memory;
        memcpy(h->perm, perm, sizeof(int) * (size_t)n);
    }
    if (SUNContext_Create(0, &h->ctx) != 0) {
        snprintf(why, (size_t)why_len, "SUNContext_Create failed"); goto fail;
    }
    SUNContext_ClearErrHandlers(h->ctx);
    SUNContext_PushErrHandler(h->ctx, on_error, h);
    {   /* warnings (e.g. t + h == t) would go to stdout; a failure is reported anyway */
        SUNLogger logger = NULL;
        if (SUNContext_GetLogger(h->ctx, &logger) == 0 && logger)
            SUNLogger_SetWarningFilename(logger, "/dev/null");
    }
    h->y = N_VNew_Serial(n, h->ctx);
    h->work = N_VNew_Serial(n, h->ctx);
    h->dky = N_VNew_Serial(n, h->ctx);
    h->ewt = N_VNew_Serial(n, h->ctx);
    if (!h->y || !h->work || !h->dky || !h->ewt) { snprintf(why, (size_t)why_len, "N_VNew_Serial failed"); goto fail; }
    if (kind == E2H_DENSE) {
        h->a = SUNDenseMatrix(n, n, h->ctx);
        if (h->a) {
            h->ls = SUNLinSol_Dense(h->y, h->a, h->ctx);
            h->data_len = (long)n * n;
            for (int k = 0; k < nnz; ++k) h->pos[k] = cols[k] * n + rows[k];
        }
    } else if (kind == E2H_BAND) {
        h->a = SUNBandMatrix(n, mu, ml, h->ctx);
        if (h->a) {
            double *data = SUNBandMatrix_Data(h->a);
            h->ls = SUNLinSol_Band(h->y, h->a, h->ctx);
            h->data_len = (long)SUNBandMatrix_LData(h->a);
            for (int k = 0; k < nnz; ++k)  /* column j holds rows j - mu .. j + ml */
                h->pos[k] = (int)(SUNBandMatrix_Column(h->a, cols[k]) - data)
                            + rows[k] - cols[k];
        }
    } else {
        SparseMatrixFn make_matrix = (SparseMatrixFn)dlsym(RTLD_DEFAULT, "SUNSparseMatrix");
        SuperLUMTFn make_solver = (SuperLUMTFn)dlsym(RTLD_DEFAULT, "SUNLinSol_SuperLUMT");
        h->sparse_data = (SparseDataFn)dlsym(RTLD_DEFAULT, "SUNSparseMatrix_Data");
        h->sparse_rows = (SparseIndexFn)dlsym(RTLD_DEFAULT, "SUNSparseMatrix_IndexValues");
        h->sparse_colptr = (SparseIndexFn)dlsym(RTLD_DEFAULT, "SUNSparseMatrix_IndexPointers");
        if (!make_matrix || !make_solver || !h->sparse_data || !h->sparse_rows
            || !h->sparse_colptr) {
            snprintf(why, (size_t)why_len, "the SUNDIALS sparse matrix or SuperLU_MT solver "
                     "is not loaded");
            goto fail;
        }
        h->csc_nnz = csc_nnz;
        h->csc_rows = malloc(sizeof(sunindextype) * (csc_nnz > 0 ? (size_t)csc_nnz : one));
        h->csc_colptr = malloc(sizeof(sunindextype) * ((size_t)n + 1));
        if (!h->csc_rows || !h->csc_colptr) goto no_memory;
        for (int k = 0; k < csc_nnz; ++k) h->csc_rows[k] = csc_rows[k];
        for (int j = 0; j <= n; ++j) h->csc_colptr[j] = csc_colptr[j];
        memcpy(h->pos, csc_pos, sizeof(int) * (size_t)nnz);
        h->a = make_matrix(n, n, csc_nnz, CSC_MAT, h->ctx);
        if (h->a) h->ls = make_solver(h->y, h->a, threads, h->ctx);
    }
    if (!h->a || !h->ls) {
        snprintf(why, (size_t)why_len, "cannot create the linear solver: %s", h->message);
        goto fail;
    }
    h->mem = CVodeCreate(CV_BDF, h->ctx);
    if (!h->mem) { snprintf(why, (size_t)why_len, "CVodeCreate failed"); goto fail; }
    return h;
no_memory:
    snprintf(why, (size_t)why_len, "out of memory");
fail:
    e2h_cvode_free(h);
    return NULL;
}

/* The checks of every solver step: outputs (n_out of them) computed by `outputs`, all
   finite, those at positive[...] > 0 and those at bounded[k] >= minimum[k]; the states
   finite. outputs NULL: the states alone are checked. Kept for every later run. */
int e2h_cvode_checks(e2h_cvode *h, e2h_rhs_fn outputs, int n_out, int n_positive,
                     const int *positive, int n_bounded, const int *bounded,
                     const double *minimum)
{
    free(h->positive); free(h->bounded); free(h->minimum); free(h->obuf);
    h->positive = h->bounded = NULL; h->minimum = h->obuf = NULL;
    h->outputs = outputs;
    h->n_out = outputs ? n_out : 0;
    h->n_positive = outputs ? n_positive : 0;
    h->n_bounded = outputs ? n_bounded : 0;
    h->obuf = malloc(sizeof(double) * (size_t)(h->n_out > 0 ? h->n_out : 1));
    h->positive = malloc(sizeof(int) * (size_t)(h->n_positive > 0 ? h->n_positive : 1));
    h->bounded = malloc(sizeof(int) * (size_t)(h->n_bounded > 0 ? h->n_bounded : 1));
    h->minimum = malloc(sizeof(double) * (size_t)(h->n_bounded > 0 ? h->n_bounded : 1));
    if (!h->obuf || !h->positive || !h->bounded || !h->minimum) return -20;
    if (h->n_positive) memcpy(h->positive, positive, sizeof(int) * (size_t)h->n_positive);
    if (h->n_bounded) {
        memcpy(h->bounded, bounded, sizeof(int) * (size_t)h->n_bounded);
        memcpy(h->minimum, minimum, sizeof(double) * (size_t)h->n_bounded);
    }
    return 0;
}

/* 1 when the state z (CVODE's order) at t passes the checks, else 0. */
static int passes(e2h_cvode *h, double t, const double *z)
{
    if (!finite_all(z, h->n)) return 0;
    if (!h->outputs) return 1;
    h->outputs(t, to_circuit(h, z, h->ybuf), h->c, h->obuf);
    if (!finite_all(h->obuf, h->n_out)) return 0;
    for (int k = 0; k < h->n_positive; ++k)
        if (!(h->obuf[h->positive[k]] > 0.0)) return 0;
    for (int k = 0; k < h->n_bounded; ++k)
        if (!(h->obuf[h->bounded[k]] >= h->minimum[k])) return 0;
    return 1;
}

/* Where the current piece of the run ends: the next breakpoint, or the end of the run. */
static double piece_end(const e2h_cvode *h)
{
    return h->next_break < h->n_breaks ? h->breaks[h->next_break] : h->t_stop;
}

/* CVODE's counts of the current piece (reinitialisation clears them) */
static void counts(e2h_cvode *h, long *out)
{
    CVodeGetNumSteps(h->mem, out);
    CVodeGetNumRhsEvals(h->mem, out + 1);
    CVodeGetNumJacEvals(h->mem, out + 2);
    CVodeGetNumLinSolvSetups(h->mem, out + 3);
    CVodeGetNumErrTestFails(h->mem, out + 4);
    CVodeGetNumNonlinSolvConvFails(h->mem, out + 5);
    out[6] = 0;
    if (h->n_roots > 0) CVodeGetNumGEvals(h->mem, out + 6);
}

/* Restart CVODE at (t, the state in h->y) for the piece up to the next stop: a clean
   start at order 1, as the right-hand side (or its derivatives) may jump at t. */
static int restart(e2h_cvode *h, double t)
{
    int flag;
    long now[7];
    counts(h, now);
    for (int k = 0; k < 7; ++k) h->earlier[k] += now[k];
    while (h->next_break < h->n_breaks && h->breaks[h->next_break] <= t) ++h->next_break;
    if ((flag = CVodeReInit(h->mem, t, h->y)) != 0) return flag;
    return CVodeSetStopTime(h->mem, piece_end(h));
}

/* Where to restart after the breakpoint t: a few ulps past it, on the far side of the
   jump. At t itself the right-hand side may still give the law before it (t % T rounds to
   just below T at t = k T), and a first step that starts there sees the jump inside itself
   (its error test then cuts the step to nothing, by 10 a failure, until it gives up). The
   state is continuous: it holds over those ulps. t itself where that would pass the next
   stop. */
static double far_side(const e2h_cvode *h, double t, double t_end)
{
    double on = t + NUDGE_ULPS * DBL_EPSILON * fmax(1.0, fabs(t));
    int k = h->next_break;
    while (k < h->n_breaks && h->breaks[k] <= t) ++k;
    double next = k < h->n_breaks ? h->breaks[k] : h->t_stop;
    return on < next && on < t_end ? on : t;
}

/* Start a run at (t0, y0) with the constants c, up to t_stop (never stepped past), stopping
   at each of the n_breaks breakpoints (increasing; those outside (t0, t_stop) are
   ignored), and restarting there where jumps[k]. A switch that sign-changes CHATTER_ROOTS times in a row, each
   within chatter_span of the one before, is masked until the next breakpoint. */
int e2h_cvode_start(e2h_cvode *h, const double *c, int nc, double t0, const double *y0,
                    double rtol, double atol, double max_step, long max_steps, double t_stop,
                    int n_breaks, const double *breaks, const int *jumps,
                    double chatter_span)
{
    int flag;
    h->message[0] = '\0';
    memcpy(h->c, c, sizeof(double) * (size_t)nc);
    double *z0 = N_VGetArrayPointer(h->y);
    for (int k = 0; k < h->n; ++k) z0[k] = y0[h->perm ? h->perm[k] : k];
    free(h->breaks); free(h->jumps);
    h->breaks = malloc(sizeof(double) * (size_t)(n_breaks > 0 ? n_breaks : 1));
    h->jumps = malloc(sizeof(int) * (size_t)(n_breaks > 0 ? n_breaks : 1));
    if (!h->breaks || !h->jumps) return -20;
    h->n_breaks = 0;
    for (int k = 0; k < n_breaks; ++k)
        if (breaks[k] > t0 && breaks[k] < t_stop
            && (h->n_breaks == 0 || breaks[k] > h->breaks[h->n_breaks - 1])) {
            h->jumps[h->n_breaks] = jumps[k];
            h->breaks[h->n_breaks++] = breaks[k];
        }
    h->next_break = 0;
    h->t_stop = t_stop;
    h->bad = 0;
    h->chatter_span = chatter_span;
    h->chattering = -1;
    h->crawl_steps = h->steps_since_progress = 0;
    h->max_steps = max_steps;
    h->n_root_stops = h->n_chatter = h->n_breaks_hit = h->n_restarts = 0;
    for (int k = 0; k < 7; ++k) h->earlier[k] = 0;
    for (int i = 0; i < h->n_roots; ++i) {
        h->masked[i] = h->burst[i] = 0;
        h->last_root[i] = -INFINITY;
    }
    if (!h->initialised) {
        if ((flag = CVodeInit(h->mem, rhs_wrapper, t0, h->y)) != 0) return flag;
        if ((flag = CVodeSetUserData(h->mem, h)) != 0) return flag;
        if ((flag = CVodeSetLinearSolver(h->mem, h->ls, h->a)) != 0) return flag;
        if ((flag = CVodeSetJacFn(h->mem, jac_wrapper)) != 0) return flag;
        if ((flag = CVodeSetMaxHnilWarns(h->mem, -1)) != 0) return flag;
        if (h->n_roots > 0) {
            if ((flag = CVodeRootInit(h->mem, h->n_roots, root_wrapper)) != 0) return flag;
            if ((flag = CVodeSetNoInactiveRootWarn(h->mem)) != 0) return flag;
        }
        h->initialised = 1;
    } else if ((flag = CVodeReInit(h->mem, t0, h->y)) != 0) {
        return flag;
    }
    if ((flag = CVodeSStolerances(h->mem, rtol, atol)) != 0) return flag;
    if ((flag = CVodeSetMaxStep(h->mem, max_step > 0 ? max_step : 0.0)) != 0) return flag;
    if ((flag = CVodeSetMaxNumSteps(h->mem, max_steps)) != 0) return flag;
    return CVodeSetStopTime(h->mem, piece_end(h));
}

/* The highest BDF order of the run just started (Solver.start sets it for every run):
   max_order 1 to 5, a fixed cap; 0, the automatic choice between CVODE's own (up to 5) and
   order 2 by whole periods of length `period` from t0 (choose_order; no period: up to 5).
   See stability.py for why a run may cap it. */
int e2h_cvode_set_order(e2h_cvode *h, int max_order, double period, double t0)
{
    h->order_auto = max_order <= 0 && period > 0.0;
    h->q_high = max_order <= 0 ? 5 : max_order;
    h->low = h->trial = h->have_last = h->order_down = 0;
    h->period = period;
    h->period_start = t0;
    h->period_end = t0 + period;
    h->period_index = 0;
    h->next_trial = 1;
    h->backoff = 4;
    h->cost_start = 0.0;
    h->phase_next = 1;
    h->n_trials = h->low_periods = 0;
    h->guess = 0.0;
    h->guess_ratio = 0.0;
    h->steps_start = 0;
    h->win = TRIAL_WIN;
    return CVodeSetMaxOrd(h->mem, h->q_high);
}

/* The automatic choice carried across runs of one period each (the beats of a periodic
   steady state search, each from its own start): state[] holds what choose_order keeps
   from period to period, E2H_ORDER_STATE doubles: the incumbent cap (1: LOW_ORDER), whether
   a whole period of it was measured, order 2's guessed steps per step taken in it, and its
   cost at each phase point (last[]). This run is one period of the incumbent, or, with
   `trial` (and a measured period; an order-2 trial only where it was guessed less than
   GUESS_LIMIT times as dear), of the other cap, given up as choose_order gives one up; the
   high orders' trial wins at BEAT_HIGH_WIN of order 2's cost, not TRIAL_WIN: held at the
   edge of their unstable band their beats ring at the error test's level, noisier than
   order 2's at the same tolerance (70 times on an L-C branch whose high orders cost 0.6 of
   order 2's beat), so they must pay clearly; where they step over the band (15 times
   cheaper) or are held there by accuracy (0104_0001's fine beats: 5 times) they do.
   e2h_cvode_order_state reads the state back after the run. */
#define E2H_ORDER_STATE (E2H_PHASES + 4)
int e2h_cvode_resume_order(e2h_cvode *h, double period, double t0, int trial,
                           const double *state)
{
    int flag = e2h_cvode_set_order(h, 0, period, t0);
    if (flag != 0) return flag;
    h->low = state[0] != 0.0;
    h->have_last = state[1] != 0.0;
    h->guess_ratio = state[2];
    if (h->have_last) memcpy(h->last, state + 3, sizeof h->last);
    h->next_trial = LONG_MAX;  /* within the run no trial begins: the caller decides */
    h->trial = trial && h->have_last && (h->low || h->guess_ratio < GUESS_LIMIT);
    if (h->trial) {
        ++h->n_trials;
        if (h->low) h->win = BEAT_HIGH_WIN;
        h->low = !h->low;
    }
    return CVodeSetMaxOrd(h->mem, h->low ? LOW_ORDER : h->q_high);
}

void e2h_cvode_order_state(const e2h_cvode *h, double *state)
{
    state[0] = h->low;
    state[1] = h->have_last;
    state[2] = h->guess_ratio;
    memcpy(state + 3, h->last, sizeof h->last);
}

/* The steps order 2 would take for the last step's span, guessed from the third
   derivative of the high orders' history (its WRMS norm in the run's error weights):
   order 2's error test passes where STEP_BIAS 2/9 h2^3 |y'''| <= 1. Where the high orders
   ring at their stability limit the ringing inflates y''' and the guess errs high (on
   the patient model 0104_0001 at rtol 1e-4 twelvefold); where they are held by accuracy
   it is close (the same model at rtol 1e-8: 141,000 steps a period guessed, 129,000
   taken). Below order 3 there is no third derivative: a step counts as one. */
static double low_steps(e2h_cvode *h, double t)
{
    int q = 0;
    double step = 0.0;
    CVodeGetLastOrder(h->mem, &q);
    CVodeGetLastStep(h->mem, &step);
    if (q < 3 || CVodeGetDky(h->mem, t, 3, h->dky) != 0 || CVodeGetErrWeights(h->mem, h->ewt))
        return 1.0;
    const double *v = N_VGetArrayPointer(h->dky), *w = N_VGetArrayPointer(h->ewt);
    double sum = 0.0;
    for (int k = 0; k < h->n; ++k) sum += (v[k] * w[k]) * (v[k] * w[k]);
    double d3 = sqrt(sum / (h->n > 0 ? h->n : 1));
    if (!(d3 > 0.0) || !isfinite(d3)) return 1.0;
    double h2 = cbrt(1.0 / (STEP_BIAS * BDF2_ERROR * d3));
    return fabs(step) / h2;
}

/* The work of the run so far: Newton iterations (a right-hand side call and a linear
   solve each) and LU factorisations, the same for either order's steps. */
static double run_cost(e2h_cvode *h)
{
    long now[7];
    counts(h, now);
    return (double)(now[1] + h->earlier[1]) + (double)(now[3] + h->earlier[3]);
}

/* Cap the order at LOW_ORDER (low) or at the run's own cap. CVODE keeps an order above a
   lowered cap until it restarts, so a lowered cap asks the driver for a restart. */
static void set_low(e2h_cvode *h, int low)
{
    h->low = low;
    CVodeSetMaxOrd(h->mem, low ? LOW_ORDER : h->q_high);
    if (low) h->order_down = 1;
}

/* The automatic choice of the highest order, after each accepted step (at t).

   Whole periods are compared, never phases of one period. Each period run in the current
   mode (the incumbent: CVODE's own orders at first) records its cost (run_cost) at
   E2H_PHASES phase points and, at the high orders, a guess of the steps order 2 would
   take (low_steps). From period 1 on, where two whole periods remain after it to gain
   from the verdict, a period tries the other cap (a trial); order 2 only where it was
   guessed less than GUESS_LIMIT times as dear (the guess errs high, never much low: this
   skips the hopeless trials alone). The trial gives up, back to the incumbent, as soon
   as it cannot win any more (its cost past TRIAL_WIN of the incumbent's whole period) or
   is TRIAL_SLACK of that period behind the incumbent at the same phase (TRIAL_EARLY in
   its first EARLY_PHASES phase points: order 2 first follows the ringing that the high
   orders held at their error test's level, until it has decayed), so that a lost trial
   costs a few percent of a period; it wins if its whole period costs at most TRIAL_WIN of
   the incumbent's, and becomes the incumbent. The other cap is tried again `backoff`
   periods later, twice as late after each lost trial. */
static void choose_order(e2h_cvode *h, double t)
{
    double cost = run_cost(h) - h->cost_start;
    double eps = 1e-9 * h->period;
    while (h->phase_next <= E2H_PHASES
           && t >= h->period_start + h->period * h->phase_next / E2H_PHASES - eps)
        h->now_cost[h->phase_next++] = cost;
    if (!h->low && !h->trial) h->guess += low_steps(h, t);
    if (h->trial) {
        int j = (int)((t - h->period_start) / h->period * E2H_PHASES) + 1;
        if (j > E2H_PHASES) j = E2H_PHASES;
        if (j < 1) j = 1;
        double slack = j <= EARLY_PHASES ? TRIAL_EARLY : TRIAL_SLACK;
        if (cost > h->win * h->last[E2H_PHASES]
            || cost > h->last[j] + slack * h->last[E2H_PHASES]) {
            set_low(h, !h->low);
            h->trial = 0;
            h->next_trial = h->period_index + 1 + h->backoff;
            h->backoff *= 2;
        }
    }
    if (t < h->period_end - eps) return;
    /* a whole period done */
    if (h->trial) {
        h->trial = 0;
        if (cost <= h->win * h->last[E2H_PHASES]) {  /* the trial won */
            memcpy(h->last, h->now_cost, sizeof h->last);
            h->backoff = 4;
        } else {
            set_low(h, !h->low);
            h->backoff *= 2;
        }
        h->next_trial = h->period_index + 1 + h->backoff;
    } else {
        memcpy(h->last, h->now_cost, sizeof h->last);
        h->have_last = 1;
    }
    {
        long now[7];
        counts(h, now);
        long steps = now[0] + h->earlier[0];
        if (!h->low) h->guess_ratio = h->guess / (double)(steps - h->steps_start > 0 ? steps - h->steps_start : 1);
        h->steps_start = steps;
        h->guess = 0.0;
    }
    if (h->low) ++h->low_periods;
    ++h->period_index;
    h->cost_start += cost;
    while (h->period_end <= t + eps) h->period_end += h->period;  /* a step past several */
    h->period_start = h->period_end - h->period;
    h->phase_next = 1;
    h->now_cost[0] = 0.0;
    if (h->have_last && h->period_index >= h->next_trial
        && h->period_end + 2 * h->period <= h->t_stop + eps
        && (h->low || h->guess_ratio < GUESS_LIMIT)) {
        ++h->n_trials;
        h->trial = 1;
        set_low(h, !h->low);
    }
}

/* After a root return at t: count the switches found, mask the chattering ones. */
static void on_roots(e2h_cvode *h, double t)
{
    ++h->n_root_stops;
    CVodeGetRootInfo(h->mem, h->found);
    for (int i = 0; i < h->n_roots; ++i) {
        if (!h->found[i]) continue;
        h->burst[i] = (t - h->last_root[i] <= h->chatter_span) ? h->burst[i] + 1 : 1;
        h->last_root[i] = t;
        if (h->burst[i] >= CHATTER_ROOTS && !h->masked[i]) {
            h->masked[i] = 1;
            ++h->n_chatter;
            h->chattering = i;
            h->crawl_from = t;
            h->crawl_steps = 0;
        }
    }
}

/* Advance the run to t_end (its stop time), step by step, stopping and restarting at
   every breakpoint and located switch. The state at each output time times[*done] ...
   (increasing, after the start) is interpolated by CVODE, to its order, within the step
   that passes it and written to states; *done counts them (kept across calls). With
   capacity > 0 every solver step's time and state are written as well, at most capacity a
   call (*n_steps of them). Every step is checked (e2h_cvode_checks). Returns E2H_DONE once
   t_end is reached, E2H_FULL when the step buffer is full (call again), E2H_VIOLATION at
   the first step that fails the checks (its time in *t_reached, its state in the solver,
   the step before it in *t_before and before), E2H_SLIDING when a chattering switch holds
   the solver (the index of the switch in the stats), or CVODE's negative flag (the time reached
   in *t_reached; the state there stays in the solver). */
int e2h_cvode_advance(e2h_cvode *h, double t_end, int n_out, const double *times,
                      double *states, int *done, int capacity, double *step_times,
                      double *step_states, int *n_steps, double *t_reached,
                      double *t_before, double *before)
{
    double t = 0.0;
    size_t n = (size_t)h->n;
    *n_steps = 0;
    while (capacity <= 0 || *n_steps < capacity) {
        double *z = N_VGetArrayPointer(h->y);
        *t_before = *t_reached;
        copy_out(h, z, before);
        int flag = CVode(h->mem, t_end, h->y, &t, CV_ONE_STEP);
        *t_reached = t;
        if (flag < 0) return flag;
        /* CVODE's own step limit counts within one call (one step here): count them */
        if (++h->steps_since_progress > h->max_steps) return -1;
        if (h->chattering >= 0) {  /* a masked switch the solver cannot get past */
            if (t - h->crawl_from > h->chatter_span) h->chattering = -1;
            else if (++h->crawl_steps > CRAWL_STEPS) return E2H_SLIDING;
        }
        while (*done < n_out && times[*done] <= t) {
            int dflag = CVodeGetDky(h->mem, times[*done], 0, h->work);
            if (dflag < 0) return dflag;
            copy_out(h, N_VGetArrayPointer(h->work), states + (size_t)*done * n);
            ++*done;
            h->steps_since_progress = 0;
        }
        if (!passes(h, t, z)) return E2H_VIOLATION;
        h->order_down = 0;
        if (h->order_auto) choose_order(h, t);
        int down = h->order_down;
        if (capacity > 0) {
            step_times[*n_steps] = t;
            copy_out(h, z, step_states + (size_t)*n_steps * n);
            ++*n_steps;
        }
        if (t >= t_end) return E2H_DONE;
        if (flag == CV_ROOT_RETURN || flag == CV_TSTOP_RETURN || t >= piece_end(h)) {
            int jump = 1;
            if (flag == CV_ROOT_RETURN) {
                on_roots(h, t);  /* and a restart: CVODE's root history starts afresh */
            } else {
                ++h->n_breaks_hit;
                h->steps_since_progress = 0;
                jump = h->next_break < h->n_breaks && h->breaks[h->next_break] <= t
                       ? h->jumps[h->next_break] : 1;
            }
            int rflag;
            if (jump) {  /* (and a chattering switch is located again) */
                double t_on = t;
                if (flag != CV_ROOT_RETURN) {
                    for (int i = 0; i < h->n_roots; ++i) h->masked[i] = h->burst[i] = 0;
                    t_on = far_side(h, t, t_end);
                    while (*done < n_out && times[*done] <= t_on) {  /* the state holds */
                        copy_out(h, z, states + (size_t)*done * n);
                        ++*done;
                    }
                }
                rflag = restart(h, t_on);
                ++h->n_restarts;
            } else if (down) {
                rflag = restart(h, t);
            } else {  /* a kink: on to the next stop, with the history */
                while (h->next_break < h->n_breaks && h->breaks[h->next_break] <= t)
                    ++h->next_break;
                rflag = CVodeSetStopTime(h->mem, piece_end(h));
            }
            if (rflag != 0) return rflag;
        } else if (down) {
            int rflag = restart(h, t);
            if (rflag != 0) return rflag;
        }
    }
    return E2H_FULL;
}

/* The last point of the run where the right-hand side was not finite: 1 and (t, y) there,
   or 0. */
int e2h_cvode_bad_point(const e2h_cvode *h, double *t, double *y)
{
    if (!h->bad) return 0;
    *t = h->bad_t;
    memcpy(y, h->bad_y, sizeof(double) * (size_t)h->n);
    return 1;
}

/* The state the solver holds (the last step reached, also after a failure). */
void e2h_cvode_state(e2h_cvode *h, double *y)
{
    copy_out(h, N_VGetArrayPointer(h->y), y);
}

/* steps, rhs calls, Jacobians, LU factorisations, error test and convergence failures,
   switching-function calls, stops at located switches, switches masked as chattering,
   stops at breakpoints, the chattering switch that holds the solver (-1: none), restarts,
   trials of the automatic choice of the order, periods ended capped at LOW_ORDER */
void e2h_cvode_stats(e2h_cvode *h, long *out)
{
    counts(h, out);
    for (int k = 0; k < 7; ++k) out[k] += h->earlier[k];
    out[7] = h->n_root_stops;
    out[8] = h->n_chatter;
    out[9] = h->n_breaks_hit;
    out[10] = h->chattering;
    out[11] = h->n_restarts;
    out[12] = h->n_trials;
    out[13] = h->low_periods;
}
