/* A minimal FMI 2.0 Model Exchange FMU with time events, for the C engine's tests (tests/test_engine_exchange.py).
 *
 * Inputs u [m], du [m/s]; one continuous state x with der(x) = (1 + n) u, where the counter n (an output) steps
 * up by 1 at each time event t = 0.1, 0.2, ... (fmi2NewDiscreteStates reports the next as nextEventTime). So a
 * constant u gives x(t) = u (t + sum over the events t_k <= t of (t - t_k)): exact only for a host that stops
 * at each event time and restarts; a host that ignores nextEventTime keeps n = 0 and x = u t.
 * Value references: 0 u, 1 du, 2 x, 3 der(x), 4 n. Every other FMI 2.0 function returns fmi2Error. */
#include <stdlib.h>
#include <string.h>

#include "fmi2FunctionTypes.h"   /* the types only: the refused functions below are defined without prototypes */

#define PERIOD 0.1

typedef struct {
    double u, du, x, time;
    int n;
} Instance;

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String resources,
                              const fmi2CallbackFunctions *cb, fmi2Boolean visible, fmi2Boolean logging) {
    (void)name, (void)guid, (void)resources, (void)cb, (void)visible, (void)logging;
    return type == fmi2ModelExchange ? calloc(1, sizeof(Instance)) : NULL;
}

void fmi2FreeInstance(fmi2Component c) { free(c); }

fmi2Status fmi2Reset(fmi2Component c) {
    memset(c, 0, sizeof(Instance));
    return fmi2OK;
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tol_defined, fmi2Real tol, fmi2Real start,
                               fmi2Boolean stop_defined, fmi2Real stop) {
    (void)tol_defined, (void)tol, (void)stop_defined, (void)stop;
    ((Instance *)c)->time = start;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2ExitInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2Terminate(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2EnterEventMode(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) { (void)c; return fmi2OK; }

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *info) {
    Instance *m = (Instance *)c;
    if (m->time >= (m->n + 1) * PERIOD - 1e-12)   /* at (or just past) the event: count it */
        m->n++;
    memset(info, 0, sizeof *info);
    info->nextEventTimeDefined = fmi2True;
    info->nextEventTime = (m->n + 1) * PERIOD;
    return fmi2OK;
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean no_prior, fmi2Boolean *enter,
                                       fmi2Boolean *terminate) {
    (void)c, (void)no_prior;
    *enter = fmi2False;
    *terminate = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real t) {
    ((Instance *)c)->time = t;
    return fmi2OK;
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
    if (nx != 1) return fmi2Error;
    ((Instance *)c)->x = x[0];
    return fmi2OK;
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    if (nx != 1) return fmi2Error;
    x[0] = ((Instance *)c)->x;
    return fmi2OK;
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real dx[], size_t nx) {
    Instance *m = (Instance *)c;
    if (nx != 1) return fmi2Error;
    dx[0] = (1 + m->n) * m->u;
    return fmi2OK;
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real z[], size_t nz) {
    (void)c, (void)z;
    return nz == 0 ? fmi2OK : fmi2Error;
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    (void)c;
    if (nx != 1) return fmi2Error;
    x[0] = 1.0;
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    Instance *m = (Instance *)c;
    size_t i;
    for (i = 0; i < n; i++) {
        if (vr[i] == 0) m->u = v[i];
        else if (vr[i] == 1) m->du = v[i];
        else return fmi2Error;
    }
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    Instance *m = (Instance *)c;
    size_t i;
    for (i = 0; i < n; i++) {
        double values[5] = {m->u, m->du, m->x, (1 + m->n) * m->u, m->n};
        if (vr[i] > 4) return fmi2Error;
        v[i] = values[vr[i]];
    }
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) {
    (void)c, (void)vr, (void)v;
    return n == 0 ? fmi2OK : fmi2Error;
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]) {
    (void)c, (void)vr, (void)v;
    return n == 0 ? fmi2OK : fmi2Error;
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]) {
    (void)c, (void)vr, (void)v;
    return n == 0 ? fmi2OK : fmi2Error;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]) {
    (void)c, (void)vr, (void)v;
    return n == 0 ? fmi2OK : fmi2Error;
}

const char *fmi2GetTypesPlatform(void) { return "default"; }
const char *fmi2GetVersion(void) { return "2.0"; }

/* the functions this FMU does not offer (exported: a host binds every FMI 2.0 function) */
#define REFUSED(name) \
    fmi2Status name() { return fmi2Error; }
REFUSED(fmi2SetDebugLogging)
REFUSED(fmi2GetInteger)
REFUSED(fmi2GetString)
REFUSED(fmi2GetFMUstate)
REFUSED(fmi2SetFMUstate)
REFUSED(fmi2FreeFMUstate)
REFUSED(fmi2SerializedFMUstateSize)
REFUSED(fmi2SerializeFMUstate)
REFUSED(fmi2DeSerializeFMUstate)
REFUSED(fmi2GetDirectionalDerivative)
REFUSED(fmi2SetRealInputDerivatives)
REFUSED(fmi2GetRealOutputDerivatives)
REFUSED(fmi2DoStep)
REFUSED(fmi2CancelStep)
REFUSED(fmi2GetStatus)
REFUSED(fmi2GetRealStatus)
REFUSED(fmi2GetIntegerStatus)
REFUSED(fmi2GetBooleanStatus)
REFUSED(fmi2GetStringStatus)
