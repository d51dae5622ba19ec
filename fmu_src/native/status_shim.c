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
 * Logging: the inner library always logs everything to this layer; messages of
 * status fmi2Warning and worse always reach the host, the others only when the
 * host turned debug logging on (for the categories it chose, if any).
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef void *fmi2Component;
typedef void *fmi2ComponentEnvironment;
typedef void *fmi2FMUstate;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;
typedef char fmi2Char;
typedef const fmi2Char *fmi2String;
typedef char fmi2Byte;
typedef enum { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending } fmi2Status;
typedef enum { fmi2ModelExchange, fmi2CoSimulation } fmi2Type;
typedef enum { fmi2DoStepStatus, fmi2PendingStatus, fmi2LastSuccessfulTime, fmi2Terminated } fmi2StatusKind;
typedef void (*fmi2CallbackLogger)(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...);
typedef void *(*fmi2CallbackAllocateMemory)(size_t, size_t);
typedef void (*fmi2CallbackFreeMemory)(void *);
typedef void (*fmi2StepFinished)(fmi2ComponentEnvironment, fmi2Status);
typedef struct {
    fmi2CallbackLogger logger;
    fmi2CallbackAllocateMemory allocateMemory;
    fmi2CallbackFreeMemory freeMemory;
    fmi2StepFinished stepFinished;
    fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;

#define EXPORT __attribute__((visibility("default")))
#define MAX_CATEGORIES 32

typedef struct {
    void *inner;
    fmi2CallbackFunctions host;
    fmi2CallbackFunctions mine;
    int host_logging;
    size_t n_categories;
    char *categories[MAX_CATEGORIES];
    fmi2Status logged;
} Shim;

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
    X(fmi2Status, GetDirectionalDerivative, (fmi2Component, const fmi2ValueReference[], size_t,    \
                                             const fmi2ValueReference[], size_t, const fmi2Real[], \
                                             fmi2Real[]))                                          \
    X(fmi2Status, SetRealInputDerivatives, (fmi2Component, const fmi2ValueReference[], size_t,     \
                                            const fmi2Integer[], const fmi2Real[]))                \
    X(fmi2Status, GetRealOutputDerivatives, (fmi2Component, const fmi2ValueReference[], size_t,    \
                                             const fmi2Integer[], fmi2Real[]))                     \
    X(fmi2Status, DoStep, (fmi2Component, fmi2Real, fmi2Real, fmi2Boolean))                        \
    X(fmi2Status, CancelStep, (fmi2Component))                                                     \
    X(fmi2Status, GetStatus, (fmi2Component, const fmi2StatusKind, fmi2Status *))                  \
    X(fmi2Status, GetRealStatus, (fmi2Component, const fmi2StatusKind, fmi2Real *))                \
    X(fmi2Status, GetIntegerStatus, (fmi2Component, const fmi2StatusKind, fmi2Integer *))          \
    X(fmi2Status, GetBooleanStatus, (fmi2Component, const fmi2StatusKind, fmi2Boolean *))          \
    X(fmi2Status, GetStringStatus, (fmi2Component, const fmi2StatusKind, fmi2String *))

#define DECLARE(ret, name, args) typedef ret(*name##_t) args;
INNER_FUNCTIONS(DECLARE)
#define MEMBER(ret, name, args) name##_t name;
static struct { void *handle; INNER_FUNCTIONS(MEMBER) } inner;

static int load_inner(char *err, size_t n) {
    if (inner.handle) return 1;
    Dl_info info;
    if (!dladdr((void *)&load_inner, &info) || !info.dli_fname) {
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
    inner.name = (name##_t)dlsym(h, "fmi2" #name);                                                 \
    if (!inner.name) {                                                                             \
        snprintf(err, n, "airsusp status layer: %s lacks fmi2" #name, path);                       \
        dlclose(h);                                                                                \
        return 0;                                                                                  \
    }
    INNER_FUNCTIONS(LOAD)
    inner.handle = h;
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

static void shim_logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status,
                        fmi2String category, fmi2String message, ...) {
    Shim *s = (Shim *)env;
    if (status > s->logged && status != fmi2Pending) s->logged = status;
    if (!s->host.logger || !(status >= fmi2Warning || category_on(s, category))) return;
    /* The message goes on as the format string (as FMI loggers receive it); hosts that format it
       printf-style must not see a stray conversion, so every '%' is doubled. */
    const char *msg = message ? message : "";
    size_t n = strlen(msg), pct = 0;
    for (size_t i = 0; i < n; i++) pct += msg[i] == '%';
    if (pct == 0) {
        s->host.logger(s->host.componentEnvironment, instance, status, category ? category : "", msg);
        return;
    }
    char *safe = (char *)malloc(n + pct + 1);
    if (!safe) return;
    for (size_t i = 0, j = 0; i <= n; i++) {
        safe[j++] = msg[i];
        if (msg[i] == '%') safe[j++] = '%';
    }
    s->host.logger(s->host.componentEnvironment, instance, status, category ? category : "", safe);
    free(safe);
}

/* the status of a call: the worse of what the library returned and what the slave logged */
static fmi2Status merged(Shim *s, fmi2Status returned) {
    fmi2Status logged = s->logged;
    s->logged = fmi2OK;
    if (returned == fmi2Fatal || returned == fmi2Pending) return returned;
    return logged > returned ? logged : returned;
}

#define SHIM(c) ((Shim *)(c))
#define FORWARD(c, call)                                                                           \
    do {                                                                                           \
        Shim *s_ = SHIM(c);                                                                        \
        s_->logged = fmi2OK;                                                                       \
        fmi2Status st_ = call;                                                                     \
        return merged(s_, st_);                                                                    \
    } while (0)

/* ------------------------------------------------------------------ FMI 2.0 API */
EXPORT const char *fmi2GetTypesPlatform(void) { return "default"; }
EXPORT const char *fmi2GetVersion(void) { return "2.0"; }

EXPORT fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String resources,
                                     const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                                     fmi2Boolean loggingOn) {
    char err[4600];
    if (!functions) return NULL;
    if (!load_inner(err, sizeof err)) {
        if (functions->logger)
            functions->logger(functions->componentEnvironment, name, fmi2Fatal, "logStatusFatal", "%s", err);
        return NULL;
    }
    Shim *s = (Shim *)calloc(1, sizeof(Shim));
    if (!s) return NULL;
    s->host = *functions;
    s->mine = *functions;
    s->mine.logger = shim_logger;
    s->mine.componentEnvironment = s;
    s->host_logging = loggingOn;
    s->inner = inner.Instantiate(name, type, guid, resources, &s->mine, visible, 1);
    if (!s->inner) {
        free(s);
        return NULL;
    }
    s->logged = fmi2OK;
    return s;
}

EXPORT void fmi2FreeInstance(fmi2Component c) {
    if (!c) return;
    Shim *s = SHIM(c);
    inner.FreeInstance(s->inner);
    for (size_t i = 0; i < s->n_categories; i++) free(s->categories[i]);
    free(s);
}

EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t n, const fmi2String cats[]) {
    Shim *s = SHIM(c);
    for (size_t i = 0; i < s->n_categories; i++) free(s->categories[i]);
    s->n_categories = 0;
    s->host_logging = loggingOn;
    for (size_t i = 0; i < n && i < MAX_CATEGORIES; i++) {
        if (!cats[i]) continue;
        s->categories[s->n_categories] = strdup(cats[i]);
        if (s->categories[s->n_categories]) s->n_categories++;
    }
    FORWARD(c, inner.SetDebugLogging(s->inner, 1, 0, NULL));
}

#define FWD0(name)                                                                                 \
    EXPORT fmi2Status fmi2##name(fmi2Component c) { FORWARD(c, inner.name(SHIM(c)->inner)); }
FWD0(EnterInitializationMode)
FWD0(ExitInitializationMode)
FWD0(Terminate)
FWD0(Reset)
FWD0(CancelStep)

EXPORT fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolDefined, fmi2Real tol, fmi2Real start,
                                      fmi2Boolean stopDefined, fmi2Real stop) {
    FORWARD(c, inner.SetupExperiment(SHIM(c)->inner, tolDefined, tol, start, stopDefined, stop));
}

#define FWD_VALUES(name, type)                                                                     \
    EXPORT fmi2Status fmi2##name(fmi2Component c, const fmi2ValueReference vr[], size_t n, type v[]) { \
        FORWARD(c, inner.name(SHIM(c)->inner, vr, n, v));                                          \
    }
FWD_VALUES(GetReal, fmi2Real)
FWD_VALUES(GetInteger, fmi2Integer)
FWD_VALUES(GetBoolean, fmi2Boolean)
FWD_VALUES(GetString, fmi2String)
FWD_VALUES(SetReal, const fmi2Real)
FWD_VALUES(SetInteger, const fmi2Integer)
FWD_VALUES(SetBoolean, const fmi2Boolean)
FWD_VALUES(SetString, const fmi2String)

EXPORT fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *st) { FORWARD(c, inner.GetFMUstate(SHIM(c)->inner, st)); }
EXPORT fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate st) { FORWARD(c, inner.SetFMUstate(SHIM(c)->inner, st)); }
EXPORT fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *st) { FORWARD(c, inner.FreeFMUstate(SHIM(c)->inner, st)); }
EXPORT fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate st, size_t *size) {
    FORWARD(c, inner.SerializedFMUstateSize(SHIM(c)->inner, st, size));
}
EXPORT fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate st, fmi2Byte b[], size_t n) {
    FORWARD(c, inner.SerializeFMUstate(SHIM(c)->inner, st, b, n));
}
EXPORT fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n, fmi2FMUstate *st) {
    FORWARD(c, inner.DeSerializeFMUstate(SHIM(c)->inner, b, n, st));
}
EXPORT fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                               const fmi2ValueReference z[], size_t nz, const fmi2Real dv[],
                                               fmi2Real dz[]) {
    FORWARD(c, inner.GetDirectionalDerivative(SHIM(c)->inner, u, nu, z, nz, dv, dz));
}
EXPORT fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                              const fmi2Integer order[], const fmi2Real v[]) {
    FORWARD(c, inner.SetRealInputDerivatives(SHIM(c)->inner, vr, n, order, v));
}
EXPORT fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                               const fmi2Integer order[], fmi2Real v[]) {
    FORWARD(c, inner.GetRealOutputDerivatives(SHIM(c)->inner, vr, n, order, v));
}
EXPORT fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior) {
    FORWARD(c, inner.DoStep(SHIM(c)->inner, t, h, noSetPrior));
}

#define FWD_STATUS(name, type)                                                                     \
    EXPORT fmi2Status fmi2##name(fmi2Component c, const fmi2StatusKind k, type *v) {               \
        FORWARD(c, inner.name(SHIM(c)->inner, k, v));                                              \
    }
FWD_STATUS(GetStatus, fmi2Status)
FWD_STATUS(GetRealStatus, fmi2Real)
FWD_STATUS(GetIntegerStatus, fmi2Integer)
FWD_STATUS(GetBooleanStatus, fmi2Boolean)
FWD_STATUS(GetStringStatus, fmi2String)
