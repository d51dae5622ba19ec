/* The engine's Model Exchange run: one FMI 2.0 Model Exchange instance over a sampled road, integrated by
 * the CVode of the SUNDIALS libraries fmpy ships (loaded here with dlopen from the paths the caller gives),
 * every right-hand side and root function in C.
 *
 * It is airsusp_fmu.host.exchange.MEInstance.integrate, call for call: CVode BDF with dense Newton
 * (SUNDenseMatrix, SUNLinSol_Dense), relative tolerance rtol, absolute tolerances rtol times the FMU's
 * nominals (one that is not positive and finite counts as 1), no step limit, at most max_steps steps per
 * output point; the FMU's event indicators as root functions; the inputs set in every right-hand side and
 * root evaluation from the cubic Hermite road through the sampled values and rates (hermite_road of
 * airsusp_fmu.host.simulation, the same formula in the same order); the outputs at the communication points
 * read after CVode's interpolated state is set. At a root (or when fmi2CompletedIntegratorStep asks, or at
 * the FMU's nextEventTime, where CVode is stopped): fmi2EnterEventMode, fmi2NewDiscreteStates until none is
 * needed, fmi2EnterContinuousTimeMode, CVode restarted. fmi2Discard in a right-hand side is CVode's
 * recoverable failure (it retries a shorter step); worse stops the run with the FMU's status, the
 * function, the time and the log (eng_fail). SUNDIALS' own errors are kept (code, function, file,
 * message) for the caller's exception. No Python here.
 */
#include <dlfcn.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "engine.h"

/* ------------------------------------------------------------------ the SUNDIALS 7 API, as fmpy ships it */
typedef void *SUNContext;
typedef void *N_Vector;
typedef void *SUNMatrix;
typedef void *SUNLinearSolver;
typedef int (*CVRhsFn)(double t, N_Vector y, N_Vector ydot, void *user_data);
typedef int (*CVRootFn)(double t, N_Vector y, double *gout, void *user_data);
typedef void (*SUNErrHandlerFn)(int line, const char *func, const char *file, const char *msg, int err_code,
                                void *err_user_data, SUNContext sunctx);

#define CV_BDF 2
#define CV_NORMAL 1
#define CV_ROOT_RETURN 2
#define CV_TSTOP_RETURN 1

static struct {
    int loaded;
    int (*version)(int *, int *, int *, char *, int);
    int (*context_create)(int, SUNContext *);
    int (*context_free)(SUNContext *);
    int (*clear_handlers)(SUNContext);
    int (*push_handler)(SUNContext, SUNErrHandlerFn, void *);
    N_Vector (*new_serial)(long long, SUNContext);
    double *(*data)(N_Vector);
    void (*destroy)(N_Vector);
    SUNMatrix (*dense_matrix)(long long, long long, SUNContext);
    void (*matrix_destroy)(SUNMatrix);
    SUNLinearSolver (*dense_solver)(N_Vector, SUNMatrix, SUNContext);
    int (*solver_free)(SUNLinearSolver);
    void *(*create)(int, SUNContext);
    int (*init)(void *, CVRhsFn, double, N_Vector);
    int (*reinit)(void *, double, N_Vector);
    int (*sv_tolerances)(void *, double, N_Vector);
    int (*root_init)(void *, int, CVRootFn);
    int (*set_linear_solver)(void *, SUNLinearSolver, SUNMatrix);
    int (*set_max_step)(void *, double);
    int (*set_max_num_steps)(void *, long);
    int (*set_no_inactive_root_warn)(void *);
    int (*set_user_data)(void *, void *);
    int (*set_stop_time)(void *, double);
    int (*cvode)(void *, double, N_Vector, double *, int);
    int (*root_info)(void *, int *);
    int (*num_steps)(void *, long *);
    int (*num_rhs)(void *, long *);
    void (*free)(void **);
} Cv;

static void *cv_symbol(void *lib, const char *name, int *missing) {
    void *f = lib ? dlsym(lib, name) : NULL;
    if (f == NULL)
        *missing = 1;
    return f;
}

/* Load fmpy's SUNDIALS libraries (core, nvecserial, sunmatrixdense, sunlinsoldense, cvode: in this order,
 * each resolves the ones before); 0, or -1 with the reason in err. Once per process. */
int eng_cvode_load(const char *const *paths, char *err, size_t err_len) {
    void *lib[5];
    int i, missing = 0, major = 0, minor = 0, patch = 0;
    char label[16] = "";
    if (Cv.loaded)
        return 0;
    for (i = 0; i < 5; i++) {
        lib[i] = dlopen(paths[i], RTLD_NOW | RTLD_GLOBAL);
        if (lib[i] == NULL) {
            snprintf(err, err_len, "dlopen of fmpy's SUNDIALS library failed: %s", dlerror());
            return -1;
        }
    }
    *(void **)&Cv.version = cv_symbol(lib[0], "SUNDIALSGetVersionNumber", &missing);
    *(void **)&Cv.context_create = cv_symbol(lib[0], "SUNContext_Create", &missing);
    *(void **)&Cv.context_free = cv_symbol(lib[0], "SUNContext_Free", &missing);
    *(void **)&Cv.clear_handlers = cv_symbol(lib[0], "SUNContext_ClearErrHandlers", &missing);
    *(void **)&Cv.push_handler = cv_symbol(lib[0], "SUNContext_PushErrHandler", &missing);
    *(void **)&Cv.data = cv_symbol(lib[0], "N_VGetArrayPointer", &missing);
    *(void **)&Cv.destroy = cv_symbol(lib[0], "N_VDestroy", &missing);
    *(void **)&Cv.matrix_destroy = cv_symbol(lib[0], "SUNMatDestroy", &missing);
    *(void **)&Cv.solver_free = cv_symbol(lib[0], "SUNLinSolFree", &missing);
    *(void **)&Cv.new_serial = cv_symbol(lib[1], "N_VNew_Serial", &missing);
    *(void **)&Cv.dense_matrix = cv_symbol(lib[2], "SUNDenseMatrix", &missing);
    *(void **)&Cv.dense_solver = cv_symbol(lib[3], "SUNLinSol_Dense", &missing);
    *(void **)&Cv.create = cv_symbol(lib[4], "CVodeCreate", &missing);
    *(void **)&Cv.init = cv_symbol(lib[4], "CVodeInit", &missing);
    *(void **)&Cv.reinit = cv_symbol(lib[4], "CVodeReInit", &missing);
    *(void **)&Cv.sv_tolerances = cv_symbol(lib[4], "CVodeSVtolerances", &missing);
    *(void **)&Cv.root_init = cv_symbol(lib[4], "CVodeRootInit", &missing);
    *(void **)&Cv.set_linear_solver = cv_symbol(lib[4], "CVodeSetLinearSolver", &missing);
    *(void **)&Cv.set_max_step = cv_symbol(lib[4], "CVodeSetMaxStep", &missing);
    *(void **)&Cv.set_max_num_steps = cv_symbol(lib[4], "CVodeSetMaxNumSteps", &missing);
    *(void **)&Cv.set_no_inactive_root_warn = cv_symbol(lib[4], "CVodeSetNoInactiveRootWarn", &missing);
    *(void **)&Cv.set_user_data = cv_symbol(lib[4], "CVodeSetUserData", &missing);
    *(void **)&Cv.set_stop_time = cv_symbol(lib[4], "CVodeSetStopTime", &missing);
    *(void **)&Cv.cvode = cv_symbol(lib[4], "CVode", &missing);
    *(void **)&Cv.root_info = cv_symbol(lib[4], "CVodeGetRootInfo", &missing);
    *(void **)&Cv.num_steps = cv_symbol(lib[4], "CVodeGetNumSteps", &missing);
    *(void **)&Cv.num_rhs = cv_symbol(lib[4], "CVodeGetNumRhsEvals", &missing);
    *(void **)&Cv.free = cv_symbol(lib[4], "CVodeFree", &missing);
    if (missing) {
        snprintf(err, err_len, "fmpy's SUNDIALS libraries lack a function of the SUNDIALS 7 API the engine calls");
        return -1;
    }
    Cv.version(&major, &minor, &patch, label, (int)sizeof label);
    if (major != 7) {
        snprintf(err, err_len, "fmpy's SUNDIALS is version %d.%d.%d; the engine is written for SUNDIALS 7", major,
                 minor, patch);
        return -1;
    }
    Cv.loaded = 1;
    return 0;
}

/* ------------------------------------------------------------------ one run */
typedef struct {
    Engine *e;
    const EngMESettings *s;
    const EngIO *io;
    EngMEResult *res;
    size_t nx, nz;
    const double *times, *w, *dw;
    long last;           /* the last road interval's index */
    double t0, h;        /* the road grid's start and step */
    double time;         /* the last accepted time */
    long k;              /* the output row being integrated to */
    int failed;          /* a failure was recorded since CVode last returned */
    double *x, *abstol;  /* the data of the vectors below */
    N_Vector vx, vabstol;
    SUNMatrix A;
    SUNLinearSolver LS;
    SUNContext ctx;
    void *mem;
} MERun;

/* hermite_road of airsusp_fmu.host.simulation: value and rate of the cubic Hermite interpolant through the
 * samples (w, dw) of the equal-step grid, the interval found as int((t - t0) / h) clamped to the grid. */
static void me_road(const MERun *r, double time, double *in) {
    double q = (time - r->t0) / r->h, s, a, b, da, db, s2, s3;
    long k;
    if (!(q > 0.0))
        k = 0;
    else if (q >= (double)r->last)
        k = r->last;
    else
        k = (long)q;
    s = (time - r->t0) / r->h - (double)k;
    a = r->w[k];
    b = r->w[k + 1];
    da = r->dw[k] * r->h;
    db = r->dw[k + 1] * r->h;
    s2 = s * s;
    s3 = s * s * s;
    in[0] = (2 * s3 - 3 * s2 + 1) * a + (s3 - 2 * s2 + s) * da + (-2 * s3 + 3 * s2) * b + (s3 - s2) * db;
    in[1] = ((6 * s2 - 6 * s) * (a - b) + (3 * s2 - 4 * s + 1) * da + (3 * s2 - 2 * s) * db) / r->h;
}

/* Record a failure of an FMI call (its context: the time t, ENG_ME_AT_TIME); returns the status. */
static int me_fail(MERun *r, const char *function, int status, double t) {
    r->failed = 1;
    r->res->context = ENG_ME_AT_TIME;
    return eng_fail(r->e, function, status, t, r->k);
}

#define ME_CHECK(r, call, name, t)                                            \
    do {                                                                      \
        int st_ = (int)(call);                                                \
        if (st_ > fmi2Warning)                                                \
            return me_fail((r), (name), st_, (t));                            \
    } while (0)

/* The FMU's time and the road's inputs at t (what MEInstance's set_time does). */
static int me_set_time(MERun *r, double t) {
    double in[2];
    Engine *e = r->e;
    ME_CHECK(r, e->set_time(e->component, t), "fmi2SetTime", t);
    me_road(r, t, in);
    ME_CHECK(r, e->set_real(e->component, r->io->vr_in, 2, in), "fmi2SetReal", t);
    return 0;
}

/* Time, inputs and states y at t, then the derivatives (root = 0) or the indicators into out, zeroed first.
 * The three setters are all called before their statuses are checked, in MEInstance's order (so a failure
 * reports the first failing one with everything the FMU logged in the three). */
static int me_evaluate(MERun *r, double t, N_Vector y, double *out, int root) {
    static const char *const names[3] = {"fmi2SetTime", "fmi2SetReal", "fmi2SetContinuousStates"};
    Engine *e = r->e;
    fmi2Component c = e->component;
    size_t n = root ? r->nz : r->nx;
    double in[2];
    int st[3], i;
    st[0] = (int)e->set_time(c, t);
    me_road(r, t, in);
    st[1] = (int)e->set_real(c, r->io->vr_in, 2, in);
    st[2] = r->nx ? (int)e->set_states(c, Cv.data(y), r->nx) : fmi2OK;
    for (i = 0; i < 3; i++)
        if (st[i] > fmi2Warning)
            return me_fail(r, names[i], st[i], t);
    if (root) {
        memset(out, 0, sizeof(double) * n);
        ME_CHECK(r, e->get_indicators(c, out, n), "fmi2GetEventIndicators", t);
    } else if (r->nx) {
        memset(out, 0, sizeof(double) * n);
        ME_CHECK(r, e->get_derivatives(c, out, n), "fmi2GetDerivatives", t);
    } else {
        out[0] = 0.0;   /* no continuous state: CVode integrates a dummy one */
    }
    return 0;
}

/* CVode's return of a callback: 0, 1 for fmi2Discard (recoverable: CVode retries a shorter step), -1 worse. */
static int me_callback_status(int st) {
    return st == 0 ? 0 : st == fmi2Discard ? 1 : -1;
}

static int me_rhs(double t, N_Vector y, N_Vector ydot, void *user) {
    MERun *r = (MERun *)user;
    r->res->rhs_calls++;
    return me_callback_status(me_evaluate(r, t, y, Cv.data(ydot), 0));
}

static int me_root(double t, N_Vector y, double *gout, void *user) {
    MERun *r = (MERun *)user;
    r->res->root_calls++;
    return me_callback_status(me_evaluate(r, t, y, gout, 1));
}

static void me_error_handler(int line, const char *func, const char *file, const char *msg, int err_code,
                             void *user, SUNContext ctx) {
    EngMEResult *res = (EngMEResult *)user;
    (void)line;
    (void)ctx;
    res->cv_code = err_code;
    snprintf(res->cv_function, sizeof res->cv_function, "%s", func ? func : "");
    snprintf(res->cv_file, sizeof res->cv_file, "%s", file ? file : "");
    snprintf(res->cv_message, sizeof res->cv_message, "%s", msg ? msg : "");
}

/* The FMU's states into x (zeroed first: a state the FMU leaves unwritten is 0), or the dummy state 1. */
static int me_get_states(MERun *r) {
    if (r->nx == 0) {
        r->x[0] = 1.0;
        return 0;
    }
    memset(r->x, 0, sizeof(double) * r->nx);
    ME_CHECK(r, r->e->get_states(r->e->component, r->x, r->nx), "fmi2GetContinuousStates", r->time);
    return 0;
}

/* abstol = rtol x the FMU's nominals (one that is not positive and finite: 1, as MEInstance's). */
static int me_tolerances(MERun *r) {
    size_t i, n = r->nx ? r->nx : 1;
    if (r->nx) {
        memset(r->abstol, 0, sizeof(double) * r->nx);
        ME_CHECK(r, r->e->get_nominals(r->e->component, r->abstol, r->nx), "fmi2GetNominalsOfContinuousStates",
                 r->time);
    }
    for (i = 0; i < n; i++) {
        if (!(r->abstol[i] > 0.0 && r->abstol[i] < INFINITY))
            r->abstol[i] = 1.0;
        r->abstol[i] *= r->s->rtol;
    }
    return 0;
}

/* fmi2NewDiscreteStates until the FMU needs no more; *next is its next time event (INFINITY: none). */
static int me_event_iteration(MERun *r, double *next) {
    fmi2EventInfo info;
    memset(&info, 0, sizeof info);
    info.newDiscreteStatesNeeded = fmi2True;
    *next = INFINITY;
    while (info.newDiscreteStatesNeeded) {
        ME_CHECK(r, r->e->new_discrete_states(r->e->component, &info), "fmi2NewDiscreteStates", r->time);
        if (info.terminateSimulation) {
            me_fail(r, "fmi2NewDiscreteStates", fmi2Error, r->time);
            r->res->context = ENG_ME_TERMINATED;
            return fmi2Error;
        }
    }
    if (info.nextEventTimeDefined)
        *next = info.nextEventTime;
    return 0;
}

#define ME_CV(r, call)                                                        \
    do {                                                                      \
        if ((call) < 0)                                                       \
            return me_solver_failed((r), -99);                                \
    } while (0)

/* CVode returned flag < 0: the FMU's own failure if a callback recorded one, else CVode's. */
static int me_solver_failed(MERun *r, int flag) {
    if (r->failed)
        return r->e->failed_status;
    r->res->cv_flag = flag;
    r->res->context = ENG_ME_CVODE;
    return eng_fail(r->e, "CVode", fmi2Error, r->time, r->k);
}

/* The FMU's next time event as CVode's stop time (set just after CVode's (re)start, so never behind it);
 * one not after the current time is no time event. */
static int me_stop_at(MERun *r, double *next_event) {
    if (!(*next_event > r->time))
        *next_event = INFINITY;
    if (*next_event < INFINITY)
        ME_CV(r, Cv.set_stop_time(r->mem, *next_event));
    return 0;
}

static int me_create_solver(MERun *r, double *next_event) {
    size_t n = r->nx ? r->nx : 1;
    int st;
    ME_CV(r, Cv.context_create(0, &r->ctx));
    Cv.clear_handlers(r->ctx);
    ME_CV(r, Cv.push_handler(r->ctx, me_error_handler, r->res));
    r->vx = Cv.new_serial((long long)n, r->ctx);
    r->vabstol = Cv.new_serial((long long)n, r->ctx);
    if (r->vx == NULL || r->vabstol == NULL)
        return me_solver_failed(r, -20);
    r->x = Cv.data(r->vx);
    r->abstol = Cv.data(r->vabstol);
    st = me_get_states(r);
    if (st == 0)
        st = me_tolerances(r);
    if (st)
        return st;
    r->mem = Cv.create(CV_BDF, r->ctx);
    if (r->mem == NULL)
        return me_solver_failed(r, -20);
    ME_CV(r, Cv.init(r->mem, me_rhs, r->time, r->vx));
    ME_CV(r, Cv.set_user_data(r->mem, r));
    ME_CV(r, Cv.sv_tolerances(r->mem, r->s->rtol, r->vabstol));
    ME_CV(r, Cv.root_init(r->mem, (int)r->nz, me_root));
    r->A = Cv.dense_matrix((long long)n, (long long)n, r->ctx);
    r->LS = r->A ? Cv.dense_solver(r->vx, r->A, r->ctx) : NULL;
    if (r->LS == NULL)
        return me_solver_failed(r, -20);
    ME_CV(r, Cv.set_linear_solver(r->mem, r->LS, r->A));
    ME_CV(r, Cv.set_max_step(r->mem, INFINITY));
    ME_CV(r, Cv.set_max_num_steps(r->mem, r->s->max_steps));
    ME_CV(r, Cv.set_no_inactive_root_warn(r->mem));
    return me_stop_at(r, next_event);
}

static void me_free_solver(MERun *r) {
    if (r->mem) {
        long steps = 0;
        Cv.num_steps(r->mem, &steps);
        r->res->steps += steps;
        Cv.free(&r->mem);
    }
    if (r->LS)
        Cv.solver_free(r->LS);
    if (r->A)
        Cv.matrix_destroy(r->A);
    if (r->vx)
        Cv.destroy(r->vx);
    if (r->vabstol)
        Cv.destroy(r->vabstol);
    if (r->ctx)
        Cv.context_free(&r->ctx);
}

/* An event at the accepted time: event mode, the discrete states, continuous-time mode, CVode restarted
 * from the FMU's states with its nominals read again. */
static int me_event(MERun *r, double *next_event) {
    Engine *e = r->e;
    int st;
    long steps = 0;
    if (r->res->events < r->s->max_events)
        r->s->event_times[r->res->events] = r->time;
    r->res->events++;
    ME_CHECK(r, e->enter_event_mode(e->component), "fmi2EnterEventMode", r->time);
    st = me_event_iteration(r, next_event);
    if (st)
        return st;
    ME_CHECK(r, e->enter_continuous_mode(e->component), "fmi2EnterContinuousTimeMode", r->time);
    st = me_get_states(r);
    if (st == 0)
        st = me_tolerances(r);
    if (st)
        return st;
    Cv.num_steps(r->mem, &steps);   /* CVodeReInit zeroes the counters */
    r->res->steps += steps;
    ME_CV(r, Cv.reinit(r->mem, r->time, r->vx));
    ME_CV(r, Cv.sv_tolerances(r->mem, r->s->rtol, r->vabstol));
    return me_stop_at(r, next_event);
}

/* Integrate to t_end, through every event on the way (MEInstance._advance); the FMU's states are then those
 * of CVode's solution at t_end. */
static int me_advance(MERun *r, double t_end, double *next_event) {
    Engine *e = r->e;
    int st, flag, root, i;
    int roots[64];
    while (1) {
        double tret = r->time;
        int timed = *next_event <= t_end;   /* CVode's stop time is there (me_stop_at): it steps no further */
        double tout = timed ? *next_event : t_end;
        fmi2Boolean enter = fmi2False, terminate = fmi2False;
        st = me_get_states(r);
        if (st)
            return st;
        r->failed = 0;
        flag = Cv.cvode(r->mem, tout, r->vx, &tret, CV_NORMAL);
        st = r->nx ? (int)e->set_states(e->component, r->x, r->nx) : fmi2OK;
        if (flag < 0)   /* the failure CVode met, not this call's (refused in the error state it left) */
            return me_solver_failed(r, flag);
        if (st > fmi2Warning)
            return me_fail(r, "fmi2SetContinuousStates", st, r->time);
        root = 0;
        if (flag == CV_ROOT_RETURN && r->nz) {
            int *info = r->nz <= 64 ? roots : malloc(sizeof(int) * r->nz);
            if (info == NULL)
                return eng_fail(e, "the engine's root array (out of memory)", fmi2Fatal, tret, r->k);
            Cv.root_info(r->mem, info);
            for (i = 0; i < (int)r->nz; i++)
                root |= info[i] != 0;
            if (info != roots)
                free(info);
        }
        r->time = tret;
        st = me_set_time(r, tret);
        if (st)
            return st;
        ME_CHECK(r, e->completed_step(e->component, fmi2True, &enter, &terminate), "fmi2CompletedIntegratorStep",
                 tret);
        if (timed && tret >= *next_event)
            enter = fmi2True;
        if (!(root || enter))
            return 0;
        st = me_event(r, next_event);
        if (st)
            return st;
        if (tret >= t_end)
            return 0;
    }
}

/* A Model Exchange run over a sampled road (MEInstance.integrate after simulate's _run_me): initialize, the
 * event iteration, continuous-time mode, the inputs at times[0], row 0; then rows 1..n at times[1..n], each
 * after integrating to it. w, dw: the road's values and rates at times (an equal-step grid). res->done is the
 * number of rows written; the status is 0 or the FMU's (the failure in eng_failed_*, its context in res). */
int eng_me_simulate(Engine *e, const EngStart *start, const EngMESettings *s, const EngIO *io, long n,
                    const double *times, const double *w, const double *dw, double *rows, EngMEResult *res) {
    size_t m = io->n_real + io->n_boolean;
    double next_event = INFINITY;
    MERun r;
    int st;
    memset(res, 0, sizeof *res);
    memset(&r, 0, sizeof r);
    if (!Cv.loaded || e->fmi_type != fmi2ModelExchange)
        return eng_fail(e, "the engine's Model Exchange run (CVode not loaded or a co-simulation engine)",
                        fmi2Fatal, 0.0, -1);
    r.e = e;
    r.s = s;
    r.io = io;
    r.res = res;
    r.nx = s->nx;
    r.nz = s->nz;
    r.times = times;
    r.w = w;
    r.dw = dw;
    r.t0 = times[0];
    r.h = n > 0 ? times[1] - times[0] : 1.0;
    r.last = n > 0 ? n - 1 : 0;
    r.k = -1;
    st = eng_initialize(e, start);
    if (st)
        return st;
    r.time = times[0];
    r.k = 0;
    st = me_event_iteration(&r, &next_event);
    if (st == 0) {
        int cs = (int)e->enter_continuous_mode(e->component);
        if (cs > fmi2Warning)
            st = me_fail(&r, "fmi2EnterContinuousTimeMode", cs, r.time);
    }
    if (st) {
        res->context = ENG_ME_INITIALIZATION;
        return st;
    }
    {   /* the inputs at the start, set as simulate sets them (no time context), then row 0 */
        double in[2];
        me_road(&r, times[0], in);
        st = (int)e->set_real(e->component, io->vr_in, 2, in);
        st = st > fmi2Warning ? eng_fail(e, "fmi2SetReal", st, r.time, 0) : eng_read(e, io, rows);
        if (st) {
            e->failed_step = 0;   /* not initialization's (eng_read says -1) */
            res->context = ENG_ME_PLAIN;
            return st;
        }
    }
    res->done = 1;
    st = me_set_time(&r, r.time);
    if (st == 0)
        st = me_create_solver(&r, &next_event);
    for (r.k = 0; st == 0 && r.k < n; r.k++) {
        st = me_advance(&r, times[r.k + 1], &next_event);
        if (st == 0) {
            st = eng_read(e, io, rows + m * (size_t)(r.k + 1));
            if (st) {
                e->failed_step = r.k;
                res->context = ENG_ME_PLAIN;
            }
        }
        if (st == 0)
            res->done = r.k + 2;
    }
    res->time = r.time;
    me_free_solver(&r);
    return st;
}
