/*
 * airsusp-fmu native status layer (FMI 2.0 co-simulation).
 *
 * pythonfmu 0.7.0's native library can return only fmi2OK, fmi2Discard (do_step
 * returned False) or fmi2Fatal (any Python exception, whose text it loses, and
 * after which it tears the instance down). FMI 2.0 wants fmi2Error for a refused
 * value or a failed step. This layer is the FMU's binary: it loads pythonfmu's
 * library (pythonfmu-export.so, beside this file), forwards every call to it, and
 * returns the worse of the forwarded status and the worst status the Python slave
 * logged during that call. The slave reports an error by logging it with status
 * fmi2Error and returning normally.
 *
 * It is also the one place that holds the FMI contract of a call sequence:
 * - the FMI 2.0 co-simulation state machine (fmi2_state_machine.h): a call the
 *   instance's state does not allow is refused with fmi2Error and a message, and
 *   never reaches the model; after fmi2Error the instance is in state error, after
 *   fmi2Discard in stepFailed (restore a state with fmi2SetFMUstate, or fmi2Reset);
 * - the instance's time: fmi2DoStep must start where the last step ended (up to
 *   the rounding masters accumulate); a master that goes back restores a state,
 *   which carries the time and the machine state;
 * - FMU states wrap pythonfmu's with the machine state and the time; serialized
 *   states carry the header both kinds share (airsusp_state.h: magic, version,
 *   machine state, time, a hash of the GUID, FNV-1a checksum), so bytes that are
 *   not a state of this FMU are refused here with fmi2Error;
 * - the status inquiries (fmi2Get*Status), which pythonfmu does not answer;
 * - fmi2Instantiate refuses a GUID that is not the FMU's own, which pythonfmu does not check, and names a
 *   NULL instanceName "", as the native kind does;
 * - a NULL component is refused by every function.
 *
 * Every refusal is worded from the table both kinds share (fmi2_messages.h).
 *
 * Logging: the inner library always logs everything to this layer; messages of
 * status fmi2Warning and worse always reach the host, the others only when the
 * host turned debug logging on (for the categories it chose, if any). This
 * layer's own messages take the same path.
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "airsusp_state.h"
#include "fmi2Functions.h"
#include "fmi2_messages.h"
#include "fmi2_state_machine.h"

#define EXPORT FMI2_Export
#define MAX_CATEGORIES 32

/* The FMU's own GUID and model identifier, as its modelDescription.xml has them, for fmi2Instantiate to
   refuse another GUID. pythonfmu draws the GUID when it builds the FMU, so the build compiles this layer
   for each FMU with both defined as C string literals (airsusp_fmu/export/build.py). Compiled in, they are
   known whatever fmuResourceLocation a host gives and with no file to find and parse. */
#if !defined(AIRSUSP_GUID) || !defined(AIRSUSP_MODEL_IDENTIFIER)
#error "AIRSUSP_GUID and AIRSUSP_MODEL_IDENTIFIER (the FMU's, as C string literals) must be defined"
#endif

typedef struct {
    void *inner;
    fmi2CallbackFunctions host;
    fmi2CallbackFunctions mine;
    int host_logging;
    size_t n_categories;
    char *categories[MAX_CATEGORIES];
    fmi2Status logged;
    char *name;             /* instance name, for this layer's own messages */
    uint64_t guid_hash;     /* of the GUID given at fmi2Instantiate: serialized states carry it */
    int state;              /* one FMI2SM_* bit */
    double start_time;      /* from fmi2SetupExperiment */
    double time;            /* the instance's time: where the next fmi2DoStep must start */
    double last_successful; /* end of the last completed step (fmi2LastSuccessfulTime) */
    int stop_defined;       /* fmi2SetupExperiment's stopTime: no step may end after it */
    double stop_time;
} Shim;

/* an FMU state as the host holds it: pythonfmu's state with the machine state and the time */
#define STATE_MAGIC 0x41534d53u /* "ASMS" */
typedef struct {
    uint32_t magic;
    int state;
    double time;
    double last_successful;
    fmi2FMUstate inner;
} ShimState;


/* ------------------------------------------------------------------ the inner library */
#define INNER_FUNCTIONS(X)                                                                          \
    X(const char *, GetTypesPlatform, (void))                                                      \
    X(const char *, GetVersion, (void))                                                            \
    X(fmi2Component, Instantiate, (fmi2String, fmi2Type, fmi2String, fmi2String,                   \
                                   const fmi2CallbackFunctions *, fmi2Boolean, fmi2Boolean))       \
    X(void, FreeInstance, (fmi2Component))                                                         \
    X(fmi2Status, SetDebugLogging, (fmi2Component, fmi2Boolean, size_t, const fmi2String[]))       \
    X(fmi2Status, SetupExperiment, (fmi2Component, fmi2Boolean, fmi2Real, fmi2Real, fmi2Boolean,   \
                                    fmi2Real))                                                     \
    X(fmi2Status, EnterInitializationMode, (fmi2Component))                                        \
    X(fmi2Status, ExitInitializationMode, (fmi2Component))                                         \
    X(fmi2Status, Terminate, (fmi2Component))                                                      \
    X(fmi2Status, Reset, (fmi2Component))                                                          \
    X(fmi2Status, GetReal, (fmi2Component, const fmi2ValueReference[], size_t, fmi2Real[]))        \
    X(fmi2Status, GetInteger, (fmi2Component, const fmi2ValueReference[], size_t, fmi2Integer[]))  \
    X(fmi2Status, GetBoolean, (fmi2Component, const fmi2ValueReference[], size_t, fmi2Boolean[]))  \
    X(fmi2Status, GetString, (fmi2Component, const fmi2ValueReference[], size_t, fmi2String[]))    \
    X(fmi2Status, SetReal, (fmi2Component, const fmi2ValueReference[], size_t, const fmi2Real[]))  \
    X(fmi2Status, SetInteger, (fmi2Component, const fmi2ValueReference[], size_t,                 \
                               const fmi2Integer[]))                                               \
    X(fmi2Status, SetBoolean, (fmi2Component, const fmi2ValueReference[], size_t,                 \
                               const fmi2Boolean[]))                                               \
    X(fmi2Status, SetString, (fmi2Component, const fmi2ValueReference[], size_t,                  \
                              const fmi2String[]))                                                 \
    X(fmi2Status, GetFMUstate, (fmi2Component, fmi2FMUstate *))                                    \
    X(fmi2Status, SetFMUstate, (fmi2Component, fmi2FMUstate))                                      \
    X(fmi2Status, FreeFMUstate, (fmi2Component, fmi2FMUstate *))                                   \
    X(fmi2Status, SerializedFMUstateSize, (fmi2Component, fmi2FMUstate, size_t *))                 \
    X(fmi2Status, SerializeFMUstate, (fmi2Component, fmi2FMUstate, fmi2Byte[], size_t))            \
    X(fmi2Status, DeSerializeFMUstate, (fmi2Component, const fmi2Byte[], size_t, fmi2FMUstate *))  \
    X(fmi2Status, DoStep, (fmi2Component, fmi2Real, fmi2Real, fmi2Boolean))

#define DECLARE(ret, name, args) typedef ret(*name##_t) args;
INNER_FUNCTIONS(DECLARE)
#define MEMBER(ret, name, args) name##_t name;
static struct { void *handle; INNER_FUNCTIONS(MEMBER) } inner;

/* pythonfmu 0.7.0's library keeps its Python state in a static shared_ptr, destroyed by an exit handler
   the library registers when it is loaded; its unload hook (run at exit after every exit handler, since
   the library's C++ symbols keep it loaded to the end) then assigns to the destroyed object: a use after
   free that corrupted the heap at exit ("corrupted double-linked list", exit 134). The library's own
   release function, called from an exit handler registered after the library was loaded (so it runs
   before the library's), releases the state while it is alive; the later assignments are then to an
   empty pointer and do nothing. */
static void (*release_python_state)(void);

static void release_python_state_now(void) {
    if (release_python_state) release_python_state();
}

static void release_python_state_at_exit(void *h) {
    static int registered;
    *(void **)&release_python_state = dlsym(h, "finalizePythonInterpreter");
    if (release_python_state && !registered && atexit(release_python_state_now) == 0) registered = 1;
}

/* pythonfmu imports the slave, its base, the physics and its own package from resources/ during
   fmi2Instantiate; with the host's sys.dont_write_bytecode off, that writes __pycache__ folders into the
   FMU's extraction folder (an FMU writes no file). The import runs with it on and the host's value is put
   back after. The Python C API is the host process's (as pythonfmu's library finds it); where there is
   none, or no interpreter yet, nothing is done. */
typedef struct {
    void *(*get)(const char *);
    int (*set)(const char *, void *);
    void (*incref)(void *);
    void (*decref)(void *);
    int (*ensure)(void);
    void (*release)(int);
    void *true_object;
    void *saved;
    int gil;
} no_bytecode_scope;

static int no_bytecode_begin(no_bytecode_scope *b) {
    int (*initialized)(void);
    *(void **)&initialized = dlsym(RTLD_DEFAULT, "Py_IsInitialized"); /* POSIX's form: ISO C has no such cast */
    memset(b, 0, sizeof *b);
    *(void **)&b->get = dlsym(RTLD_DEFAULT, "PySys_GetObject");
    *(void **)&b->set = dlsym(RTLD_DEFAULT, "PySys_SetObject");
    *(void **)&b->incref = dlsym(RTLD_DEFAULT, "Py_IncRef");
    *(void **)&b->decref = dlsym(RTLD_DEFAULT, "Py_DecRef");
    *(void **)&b->ensure = dlsym(RTLD_DEFAULT, "PyGILState_Ensure");
    *(void **)&b->release = dlsym(RTLD_DEFAULT, "PyGILState_Release");
    b->true_object = dlsym(RTLD_DEFAULT, "_Py_TrueStruct");
    if (!initialized || !initialized() || !b->get || !b->set || !b->incref || !b->decref || !b->ensure ||
        !b->release || !b->true_object)
        return 0;
    b->gil = b->ensure();
    b->saved = b->get("dont_write_bytecode");
    if (b->saved) b->incref(b->saved);
    b->set("dont_write_bytecode", b->true_object);
    b->release(b->gil);
    return 1;
}

static void no_bytecode_end(no_bytecode_scope *b) {
    b->gil = b->ensure();
    if (b->saved) {
        b->set("dont_write_bytecode", b->saved);
        b->decref(b->saved);
    }
    b->release(b->gil);
}

static int load_inner(char *err, size_t n) {
    if (inner.handle) return 1;
    Dl_info info;
    if (!dladdr((const void *)&inner, &info) || !info.dli_fname) { /* the library that holds this layer's data */
        snprintf(err, n, "airsusp status layer: cannot locate its own library");
        return 0;
    }
    char path[4096];
    snprintf(path, sizeof path, "%s", info.dli_fname);
    char *slash = strrchr(path, '/');
    size_t dir = slash ? (size_t)(slash - path + 1) : 0;
    snprintf(path + dir, sizeof path - dir, "pythonfmu-export.so");
    void *h = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!h) {
        snprintf(err, n, "airsusp status layer: cannot load %s: %s (a C host must preload libpython3, "
                 "e.g. LD_PRELOAD=libpython3.X.so)", path, dlerror());
        return 0;
    }
#define LOAD(ret, name, args)                                                                      \
    *(void **)&inner.name = dlsym(h, "fmi2" #name);                                                \
    if (!inner.name) {                                                                             \
        snprintf(err, n, "airsusp status layer: %s lacks fmi2" #name, path);                       \
        dlclose(h);                                                                                \
        return 0;                                                                                  \
    }
    INNER_FUNCTIONS(LOAD)
    inner.handle = h;
    release_python_state_at_exit(h);
    return 1;
}

/* When the host unloads this library (fmpy does after fmi2FreeInstance), unload pythonfmu's too, so
   its own unload hook runs as it would without this layer and repeated loads do not pile up copies. */
__attribute__((destructor)) static void unload_inner(void) {
    if (inner.handle) {
        dlclose(inner.handle);
        memset(&inner, 0, sizeof inner);
    }
}

/* ------------------------------------------------------------------ logging */
static int category_on(const Shim *s, fmi2String category) {
    if (!s->host_logging) return 0;
    if (s->n_categories == 0) return 1;
    for (size_t i = 0; i < s->n_categories; i++)
        if (category && strcmp(category, s->categories[i]) == 0) return 1;
    return 0;
}

/* Pass one message to a host's logger. The message goes on as the format string (as FMI loggers
   receive it); hosts that format it printf-style must not see a stray conversion, so every '%' is
   doubled: here, and nowhere else. */
static void emit(const fmi2CallbackFunctions *host, fmi2String instance, fmi2Status status, fmi2String category,
                 const char *msg) {
    size_t n = strlen(msg), pct = 0;
    for (size_t i = 0; i < n; i++) pct += msg[i] == '%';
    if (pct == 0) {
        host->logger(host->componentEnvironment, instance, status, category ? category : "", msg);
        return;
    }
    char *safe = (char *)malloc(n + pct + 1);
    if (!safe) return;
    for (size_t i = 0, j = 0; i <= n; i++) {
        safe[j++] = msg[i];
        if (msg[i] == '%') safe[j++] = '%';
    }
    host->logger(host->componentEnvironment, instance, status, category ? category : "", safe);
    free(safe);
}

/* a message of this instance: warnings and worse always, others with debug logging on for its category */
static void to_host(Shim *s, fmi2String instance, fmi2Status status, fmi2String category, const char *msg) {
    if (s->host.logger && (status >= fmi2Warning || category_on(s, category)))
        emit(&s->host, instance, status, category, msg);
}

/* the logger pythonfmu's library calls: record the worst status of the call, pass the message on */
static void shim_logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status,
                        fmi2String category, fmi2String message, ...) {
    Shim *s = (Shim *)env;
    if (status > s->logged && status != fmi2Pending) s->logged = status;
    to_host(s, instance, status, category, message ? message : "");
}

/* this layer's own message (printf-style), with the category pythonfmu uses for the status */
static void report(Shim *s, fmi2Status status, const char *fmt, ...) {
    char msg[1024];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    const char *category = status == fmi2Error ? "logStatusError" : status == fmi2Discard ? "logStatusDiscard"
                           : status == fmi2Warning ? "logStatusWarning" : "logAll";
    to_host(s, s->name, status, category, msg);
}

/* ------------------------------------------------------------------ the state machine */
/* Is `function` allowed in the instance's state? If not: a message, state error (fatal stays fatal). */
static int allowed(Shim *s, int mask, const char *function) {
    if (s->state & mask) return 1;
    char text[512];
    fmi2sm_refusal(text, sizeof text, function, s->state, mask);
    report(s, fmi2Error, "%s", text);
    s->state = fmi2sm_after_refusal(s->state);
    return 0;
}

/* a refused argument: a message, state error */
static fmi2Status refuse(Shim *s, const char *fmt, ...) {
    char msg[1024];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    report(s, fmi2Error, "%s", msg);
    if (s->state != FMI2SM_FATAL) s->state = FMI2SM_ERROR;
    return fmi2Error;
}

/* the status of a forwarded call: the worse of what the library returned and what the slave logged;
   the machine moves on by the standard's table */
static fmi2Status finish(Shim *s, fmi2sm_call call, fmi2Status returned) {
    fmi2Status logged = s->logged, st = returned;
    s->logged = fmi2OK;
    if (returned != fmi2Fatal && returned != fmi2Pending && logged > returned) st = logged;
    s->state = fmi2sm_after(s->state, call, (int)st);
    return st;
}

#define SHIM(c) ((Shim *)(c))
/* every function: refuse a NULL component (there is no logger to tell), then the state machine */
#define BEGIN(c, F)                                                                                \
    if (!(c)) return fmi2Error;                                                                    \
    Shim *s = SHIM(c);                                                                             \
    if (!allowed(s, FMI2SM_ALLOWED_##F, "fmi2" #F)) return fmi2Error;                              \
    s->logged = fmi2OK
#define FORWARD(c, F, call_kind, call) \
    do {                               \
        BEGIN(c, F);                   \
        return finish(s, call_kind, call); \
    } while (0)
/* a pointer argument the call cannot do without */
#define REQUIRE(s, cond, F, what) \
    if (!(cond)) return refuse(s, FMI2MSG_NULL, "fmi2" #F, what)

/* ------------------------------------------------------------------ FMI 2.0 API */
EXPORT const char *fmi2GetTypesPlatform(void) { return "default"; }
EXPORT const char *fmi2GetVersion(void) { return "2.0"; }


EXPORT fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String resources,
                                     const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                                     fmi2Boolean loggingOn) {
    char err[4600], wrong_guid[2048];
    if (!functions) return NULL;
    /* FMI 2.0 asks for a non-NULL name; a host that passes NULL gets an instance named "", as the native kind
       gives it, rather than a refusal one kind makes and the other does not */
    if (!name) name = "";
    const char *problem = type != fmi2CoSimulation ? "this FMU implements co-simulation only (fmuType must be "
                                                     "fmi2CoSimulation)" : NULL;
    /* checked after the type, as the native kind does, and worded as it words it (without "fmi2Instantiate: ") */
    if (!problem && fmi2msg_guid_problem(wrong_guid, sizeof wrong_guid, AIRSUSP_MODEL_IDENTIFIER, guid,
                                         AIRSUSP_GUID)) {
        if (functions->logger) emit(functions, name, fmi2Error, "logStatusError", wrong_guid);
        return NULL;
    }
    if (!problem && !resources) problem = "fmuResourceLocation is NULL";
    if (problem || !load_inner(err, sizeof err)) {
        char msg[4700];
        snprintf(msg, sizeof msg, "fmi2Instantiate: %s", problem ? problem : err);
        if (functions->logger)
            emit(functions, name, problem ? fmi2Error : fmi2Fatal,
                 problem ? "logStatusError" : "logStatusFatal", msg);
        return NULL;
    }
    Shim *s = (Shim *)calloc(1, sizeof(Shim));
    if (!s || !(s->name = strdup(name))) {
        free(s);
        return NULL;
    }
    s->host = *functions;
    s->mine = *functions;
    s->mine.logger = shim_logger;
    s->mine.componentEnvironment = s;
    s->host_logging = loggingOn;
    s->guid_hash = airsusp_guid_hash(guid);
    no_bytecode_scope scope;
    int scoped = no_bytecode_begin(&scope);
    s->inner = inner.Instantiate(name, type, guid, resources, &s->mine, visible, 1);
    if (scoped) no_bytecode_end(&scope);
    if (!s->inner) {
        free(s->name);
        free(s);
        return NULL;
    }
    s->logged = fmi2OK;
    s->state = FMI2SM_INSTANTIATED;
    return s;
}

EXPORT void fmi2FreeInstance(fmi2Component c) {
    if (!c) return;
    Shim *s = SHIM(c);
    /* after fmi2Fatal pythonfmu has already released its Python objects: freeing its instance again
       would release them twice, so only this layer's memory goes */
    if (s->state != FMI2SM_FATAL) inner.FreeInstance(s->inner);
    for (size_t i = 0; i < s->n_categories; i++) free(s->categories[i]);
    free(s->name);
    free(s);
}

EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t n, const fmi2String cats[]) {
    BEGIN(c, SetDebugLogging);
    REQUIRE(s, n == 0 || cats, SetDebugLogging, FMI2MSG_NULL_CATEGORIES);
    for (size_t i = 0; i < n; i++) {
        if (!fmi2msg_known_category(cats[i]))
            return refuse(s, FMI2MSG_CATEGORY, (unsigned long)i, cats[i] ? cats[i] : "(null)");
    }
    if (n > MAX_CATEGORIES) n = MAX_CATEGORIES;
    for (size_t i = 0; i < s->n_categories; i++) free(s->categories[i]);
    s->n_categories = 0;
    s->host_logging = loggingOn;
    for (size_t i = 0; i < n; i++) {
        s->categories[s->n_categories] = strdup(cats[i]);
        if (s->categories[s->n_categories]) s->n_categories++;
    }
    return finish(s, FMI2SM_CALL_OTHER, inner.SetDebugLogging(s->inner, 1, 0, NULL));
}

EXPORT fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolDefined, fmi2Real tol, fmi2Real start,
                                      fmi2Boolean stopDefined, fmi2Real stop) {
    BEGIN(c, SetupExperiment);
    char a[40], b[40];
    fmi2msg_repr(start, a, sizeof a);
    if (!isfinite(start)) return refuse(s, FMI2MSG_START_TIME, a);
    fmi2msg_repr(stop, b, sizeof b);
    if (stopDefined && !(stop >= start)) return refuse(s, FMI2MSG_STOP_TIME, b, a);
    s->start_time = s->time = s->last_successful = start;
    s->stop_defined = stopDefined ? 1 : 0;
    s->stop_time = stop;
    return finish(s, FMI2SM_CALL_OTHER, inner.SetupExperiment(s->inner, tolDefined, tol, start, stopDefined, stop));
}

EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    FORWARD(c, EnterInitializationMode, FMI2SM_CALL_ENTER_INITIALIZATION, inner.EnterInitializationMode(s->inner));
}
EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    FORWARD(c, ExitInitializationMode, FMI2SM_CALL_EXIT_INITIALIZATION, inner.ExitInitializationMode(s->inner));
}
EXPORT fmi2Status fmi2Terminate(fmi2Component c) {
    FORWARD(c, Terminate, FMI2SM_CALL_TERMINATE, inner.Terminate(s->inner));
}
EXPORT fmi2Status fmi2Reset(fmi2Component c) {
    BEGIN(c, Reset);
    s->start_time = s->time = s->last_successful = 0.0;
    s->stop_defined = 0;
    return finish(s, FMI2SM_CALL_RESET, inner.Reset(s->inner));
}

#define FWD_VALUES(name, type)                                                                     \
    EXPORT fmi2Status fmi2##name(fmi2Component c, const fmi2ValueReference vr[], size_t n, type v[]) { \
        BEGIN(c, name);                                                                            \
        REQUIRE(s, n == 0 || (vr && v), name, FMI2MSG_NULL_VALUES);                                \
        return finish(s, FMI2SM_CALL_OTHER, inner.name(s->inner, vr, n, v));                       \
    }
FWD_VALUES(GetReal, fmi2Real)
FWD_VALUES(GetInteger, fmi2Integer)
FWD_VALUES(GetBoolean, fmi2Boolean)
FWD_VALUES(GetString, fmi2String)
FWD_VALUES(SetReal, const fmi2Real)
FWD_VALUES(SetInteger, const fmi2Integer)
FWD_VALUES(SetBoolean, const fmi2Boolean)
FWD_VALUES(SetString, const fmi2String)

/* ------------------------------------------------------------------ stepping */

EXPORT fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior) {
    BEGIN(c, DoStep);
    if (!(fabs(t - s->time) <= fmi2msg_time_tolerance(s->time))) {
        char text[512];
        fmi2msg_step_time(text, sizeof text, t, s->time);
        return refuse(s, "%s", text);
    }
    {
        char text[512];
        if (fmi2msg_past_stop(text, sizeof text, s->stop_defined, s->stop_time, t + h)) return refuse(s, "%s", text);
    }
    fmi2Status st = finish(s, FMI2SM_CALL_DO_STEP, inner.DoStep(s->inner, t, h, noSetPrior));
    if (st <= fmi2Warning) s->time = s->last_successful = t + h;
    return st;
}

EXPORT fmi2Status fmi2CancelStep(fmi2Component c) {
    /* fmi2DoStep never returns fmi2Pending, so there is never a step to cancel: the table refuses it */
    BEGIN(c, CancelStep);
    return finish(s, FMI2SM_CALL_CANCEL_STEP, fmi2OK);
}

EXPORT fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                               const fmi2ValueReference z[], size_t nz, const fmi2Real dv[],
                                               fmi2Real dz[]) {
    (void)u, (void)nu, (void)z, (void)nz, (void)dv, (void)dz;
    BEGIN(c, GetDirectionalDerivative);
    return refuse(s, FMI2MSG_NO_DIRECTIONAL_DERIVATIVE);
}
EXPORT fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                              const fmi2Integer order[], const fmi2Real v[]) {
    (void)vr, (void)n, (void)order, (void)v;
    BEGIN(c, SetRealInputDerivatives);
    return refuse(s, FMI2MSG_NO_INPUT_DERIVATIVES);
}
EXPORT fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                               const fmi2Integer order[], fmi2Real v[]) {
    (void)vr, (void)n, (void)order, (void)v;
    BEGIN(c, GetRealOutputDerivatives);
    return refuse(s, FMI2MSG_NO_OUTPUT_DERIVATIVES);
}

/* ------------------------------------------------------------------ status inquiries */
static fmi2Status not_available(Shim *s, const char *function, fmi2StatusKind k) {
    report(s, fmi2Discard, FMI2MSG_STATUS_KIND, function, (int)k);
    return fmi2Discard;
}

EXPORT fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind k, fmi2Status *v) {
    BEGIN(c, GetStatus);
    REQUIRE(s, v, GetStatus, FMI2MSG_NULL_VALUE);
    return not_available(s, "fmi2GetStatus", k);
}
EXPORT fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind k, fmi2Real *v) {
    BEGIN(c, GetRealStatus);
    REQUIRE(s, v, GetRealStatus, FMI2MSG_NULL_VALUE);
    if (k != fmi2LastSuccessfulTime) return not_available(s, "fmi2GetRealStatus", k);
    *v = s->last_successful;
    return fmi2OK;
}
EXPORT fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind k, fmi2Integer *v) {
    BEGIN(c, GetIntegerStatus);
    REQUIRE(s, v, GetIntegerStatus, FMI2MSG_NULL_VALUE);
    return not_available(s, "fmi2GetIntegerStatus", k);
}
EXPORT fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind k, fmi2Boolean *v) {
    BEGIN(c, GetBooleanStatus);
    REQUIRE(s, v, GetBooleanStatus, FMI2MSG_NULL_VALUE);
    if (k != fmi2Terminated) return not_available(s, "fmi2GetBooleanStatus", k);
    *v = 0; /* the FMU never asks to end the simulation: a discarded step can be retried shorter */
    return fmi2OK;
}
EXPORT fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind k, fmi2String *v) {
    BEGIN(c, GetStringStatus);
    REQUIRE(s, v, GetStringStatus, FMI2MSG_NULL_VALUE);
    return not_available(s, "fmi2GetStringStatus", k);
}

/* ------------------------------------------------------------------ FMU states */
static ShimState *own_state(fmi2FMUstate st) {
    ShimState *w = (ShimState *)st;
    return w && w->magic == STATE_MAGIC ? w : NULL;
}

EXPORT fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *st) {
    BEGIN(c, GetFMUstate);
    REQUIRE(s, st, GetFMUstate, FMI2MSG_NULL_STATE);
    ShimState *w = *st ? own_state(*st) : (ShimState *)calloc(1, sizeof(ShimState));
    if (!w) return *st ? refuse(s, FMI2MSG_NOT_A_STATE_TO_OVERWRITE) : refuse(s, FMI2MSG_OUT_OF_MEMORY, "fmi2GetFMUstate");
    fmi2FMUstate fresh = NULL;
    fmi2Status r = finish(s, FMI2SM_CALL_OTHER, inner.GetFMUstate(s->inner, &fresh));
    if (r > fmi2Warning) {
        if (!*st) free(w);
        return r;
    }
    if (w->inner) inner.FreeFMUstate(s->inner, &w->inner); /* a state given back to be overwritten */
    w->magic = STATE_MAGIC;
    w->state = s->state;
    w->time = s->time;
    w->last_successful = s->last_successful;
    w->inner = fresh;
    *st = w;
    return r;
}

EXPORT fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate st) {
    BEGIN(c, SetFMUstate);
    ShimState *w = own_state(st);
    if (!w) return refuse(s, FMI2MSG_NOT_A_STATE, "fmi2SetFMUstate");
    fmi2Status r = finish(s, FMI2SM_CALL_OTHER, inner.SetFMUstate(s->inner, w->inner));
    if (r <= fmi2Warning) {
        s->state = w->state;
        s->time = w->time;
        s->last_successful = w->last_successful;
    }
    return r;
}

EXPORT fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *st) {
    BEGIN(c, FreeFMUstate);
    if (!st || !*st) return fmi2OK; /* the standard: a NULL state is ignored */
    ShimState *w = own_state(*st);
    if (!w) return refuse(s, FMI2MSG_NOT_A_STATE, "fmi2FreeFMUstate");
    fmi2Status r = finish(s, FMI2SM_CALL_OTHER, inner.FreeFMUstate(s->inner, &w->inner));
    w->magic = 0;
    free(w);
    *st = NULL;
    return r;
}

/* the serialized form: the header of fmi2_messages.h, then pythonfmu's bytes */
typedef airsusp_serial_header SerialHeader;

EXPORT fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate st, size_t *size) {
    BEGIN(c, SerializedFMUstateSize);
    ShimState *w = own_state(st);
    if (!w) return refuse(s, FMI2MSG_NOT_A_STATE, "fmi2SerializedFMUstateSize");
    REQUIRE(s, size, SerializedFMUstateSize, FMI2MSG_NULL_SIZE);
    size_t n = 0;
    fmi2Status r = finish(s, FMI2SM_CALL_OTHER, inner.SerializedFMUstateSize(s->inner, w->inner, &n));
    if (r <= fmi2Warning) *size = sizeof(airsusp_serial_header) + n;
    return r;
}

EXPORT fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate st, fmi2Byte b[], size_t n) {
    BEGIN(c, SerializeFMUstate);
    ShimState *w = own_state(st);
    if (!w) return refuse(s, FMI2MSG_NOT_A_STATE, "fmi2SerializeFMUstate");
    REQUIRE(s, b, SerializeFMUstate, FMI2MSG_NULL_BYTES);
    size_t need = 0;
    fmi2Status r = finish(s, FMI2SM_CALL_OTHER, inner.SerializedFMUstateSize(s->inner, w->inner, &need));
    if (r > fmi2Warning) return r;
    if (n < sizeof(SerialHeader) + need)
        return refuse(s, FMI2MSG_SHORT_BUFFER, (unsigned long)n, (unsigned long)(sizeof(SerialHeader) + need));
    r = finish(s, FMI2SM_CALL_OTHER, inner.SerializeFMUstate(s->inner, w->inner, b + sizeof(SerialHeader), need));
    if (r > fmi2Warning) return r;
    SerialHeader hd;
    hd = airsusp_serial_header_of(w->state, w->time, w->last_successful, s->guid_hash, b + sizeof(SerialHeader), need);
    memcpy(b, &hd, sizeof hd);
    return r;
}

EXPORT fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n, fmi2FMUstate *st) {
    BEGIN(c, DeSerializeFMUstate);
    REQUIRE(s, st, DeSerializeFMUstate, FMI2MSG_NULL_STATE);
    SerialHeader hd;
    const char *problem = airsusp_serial_problem(b, n, s->guid_hash, &hd);
    if (problem) return refuse(s, FMI2MSG_NOT_SERIALIZED, (unsigned long)n, problem);
    ShimState *w = (ShimState *)calloc(1, sizeof(ShimState));
    if (!w) return refuse(s, FMI2MSG_OUT_OF_MEMORY, "fmi2DeSerializeFMUstate");
    fmi2Status r = finish(s, FMI2SM_CALL_OTHER,
                          inner.DeSerializeFMUstate(s->inner, b + sizeof hd, (size_t)hd.size, &w->inner));
    if (r > fmi2Warning) {
        free(w);
        return r;
    }
    w->magic = STATE_MAGIC;
    w->state = hd.state;
    w->time = hd.time;
    w->last_successful = hd.last_successful;
    *st = w;
    return r;
}
