/*
 * The FMI 2.0 layer of the native airsusp FMUs: co-simulation, the twin of the Python slave
 * (airsusp_slave.py), and Model Exchange (fmi2_me.c, included at the end: one instance serves either). It
 * keeps the FMI calling sequence (the shared table fmi2_state_machine.h), the instance's values
 * (fmi2_values.c, fmi2_get_set.c) and the FMU state (fmi2_fmu_state.c); the model is airsusp_model.h, which
 * knows no FMI. The included files are one translation unit with this one: a host compiles this file only.
 *
 * The variables, their rules and rule texts come from airsusp_this_fmu (airsusp_interface.h), which the
 * build generates for each FMU (airsusp_interface.c) from the same Python metadata as its
 * modelDescription.xml: this layer knows no FMU of its own, so it is compiled once for all.
 *
 * Error contract (the same as the Python kind's): a refused value or a failed step is logged with
 * fmi2Error, naming the variable, its value, its unit and the rule; the first such error is kept
 * and the instance refuses to step until fmi2Reset. A nonlinear step the integrator cannot
 * complete is fmi2Discard (retry with a smaller step). A call the state machine does not allow is
 * fmi2Error and changes nothing. A misused call (a step from another time, a garbage FMU state,
 * bytes that are not a serialized state, a NULL argument) is refused with the message and status
 * of the table both kinds share (fmi2_messages.h); a serialized state has the same header.
 */
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "fmi2_messages.h"
#include "fmi2_state_machine.h"
#include "airsusp_model.h"
#include "airsusp_state.h"

#include "airsusp_interface.h"
#ifndef AIRSUSP_LAST_VR /* the last value reference of the FMU (the FMI 3.0 layer adds time and more) */
#define AIRSUSP_LAST_VR (AIRSUSP_N_VARIABLES - 1)
#endif

/* ------------------------------------------------------------------ the instance */
/* Everything an FMU state holds, without pointers, so it serializes as bytes. */
typedef struct {
    airsusp_params params;
    double input_values[2]; /* as the master set them */
    double w, dw;           /* the input ramp over the next step */
    double time;
    double y[AIRSUSP_MAX_STATES];
    double h_try;
    double tolerance;       /* fmi2SetupExperiment's relative tolerance of the sub-steps; 0: none given */
    int mode;               /* the mode Model Exchange holds between events */
    int initialized;
    int failed;
    int re_warned;
    unsigned char out_of_range[AIRSUSP_MAX_OUTPUTS]; /* a ranged output outside its range now (warned once) */
    int sm;                 /* the calling-sequence state it was saved in (see restore) */
    char failed_text[AIRSUSP_TEXT];
} saved_state;

typedef struct {
    char *name;
    fmi2CallbackFunctions cb;
    int logging_on;
    int sm;
    int me;                 /* instantiated for Model Exchange (else co-simulation) */
    int stop_defined;       /* fmi2SetupExperiment's stopTime: no step may end after it (an experiment's, not */
    double stop_time;       /* an FMU state's: fmi2SetFMUstate keeps it) */
    fmi2Status worst;       /* worst status logged during the current call */
    saved_state s;
    airsusp_assembly model; /* built from s.params at fmi2ExitInitializationMode */
    int out_index[AIRSUSP_MAX_VARIABLES];
    double out[AIRSUSP_MAX_OUTPUTS];
    int out_valid;
    int reading, read;      /* in an fmi2GetReal call; its outputs computed (1) or refused (-1) once, 0: not yet */
    int n_ranged, ranged[AIRSUSP_MAX_OUTPUTS]; /* the outputs that declare a range (AIRSUSP_OUTPUT_RANGED) */
} instance;

#define STATE_MAGIC 0x41495253u /* "AIRS" */

typedef struct {
    uint32_t magic;
    saved_state s;
} fmu_state;

/* ------------------------------------------------------------------ logging */
static const char *category_of(fmi2Status status) {
    switch (status) {
    case fmi2Warning: return "logStatusWarning";
    case fmi2Discard: return "logStatusDiscard";
    case fmi2Error: return "logStatusError";
    case fmi2Fatal: return "logStatusFatal";
    default: return "logAll";
    }
}

/* text into safe[n] with each '%' doubled: a message goes to the host as the logger's format string (FMI 2.0
   loggers are printf-style), so a host that formats it shows the text as written, a host's '%' included */
static void double_percent(const char *text, char *safe, size_t n) {
    size_t i, j = 0;
    for (i = 0; text[i] && j + 2 < n; i++) {
        safe[j++] = text[i];
        if (text[i] == '%') safe[j++] = '%';
    }
    safe[j] = '\0';
}

/* Log a message with status; errors are latched (the first one is kept) unless latch is 0. */
static void report(instance *c, fmi2Status status, int latch, const char *fmt, ...) {
    char text[2 * AIRSUSP_TEXT], safe[4 * AIRSUSP_TEXT];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(text, sizeof text, fmt, ap);
    va_end(ap);
    if (status > c->worst) c->worst = status;
    if (latch && status >= fmi2Error && !c->s.failed) {
        c->s.failed = 1;
        size_t n = strlen(text) < sizeof c->s.failed_text - 1 ? strlen(text) : sizeof c->s.failed_text - 1;
        memcpy(c->s.failed_text, text, n);
        c->s.failed_text[n] = '\0';
    }
    double_percent(text, safe, sizeof safe);
    if (c->cb.logger && (status >= fmi2Warning || c->logging_on))
        c->cb.logger(c->cb.componentEnvironment, c->name, status, category_of(status), safe);
}

static fmi2Status finish(instance *c, fmi2sm_call call, fmi2Status status) {
    if (c->worst > status) status = c->worst;
    c->sm = fmi2sm_after(c->sm, call, (int)status);
    return status;
}

static int allowed(instance *c, int states, const char *function) {
    c->worst = fmi2OK;
    char text[512];
    if (c->sm & states) return 1;
    fmi2sm_refusal(text, sizeof text, function, c->sm, states);
    report(c, fmi2Error, 0, "%s", text);
    c->sm = fmi2sm_after_refusal(c->sm);
    return 0;
}

#define BEGIN(function)                                                                                \
    instance *c = (instance *)component;                                                               \
    if (!c) return fmi2Error;                                                                          \
    if (!allowed(c, FMI2SM_ALLOWED_##function, "fmi2" #function)) return fmi2Error

/* A misused call: the message (a format of fmi2_messages.h), then fmi2Error and the error state. */
static fmi2Status refuse(instance *c, const char *fmt, ...) {
    char text[2 * AIRSUSP_TEXT];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(text, sizeof text, fmt, ap);
    va_end(ap);
    report(c, fmi2Error, 0, "%s", text);
    return finish(c, FMI2SM_CALL_OTHER, fmi2Error);
}
/* a pointer argument the call cannot do without */
#define REQUIRE(cond, function, what) \
    if (!(cond)) return refuse(c, FMI2MSG_NULL, "fmi2" #function, what)

#include "fmi2_values.c"

/* ------------------------------------------------------------------ FMI 2.0: platform, life cycle */
const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

/* Why fmi2Instantiate refuses its arguments, into text[n]; "" when it takes them. The GUID given and the FMU's
   own are both shown, each named, so that neither reads as the other. */
static void instantiate_problem(fmi2Type type, fmi2String guid, char *text, size_t n) {
    if (type != fmi2CoSimulation && type != fmi2ModelExchange)
        snprintf(text, n, FMI2MSG_FMU_TYPE, AIRSUSP_MODEL_IDENTIFIER);
    else if (!fmi2msg_guid_problem(text, n, AIRSUSP_MODEL_IDENTIFIER, guid, AIRSUSP_GUID))
        text[0] = '\0';
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String resources,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible, fmi2Boolean loggingOn) {
    instance *c;
    int i;
    char problem[2 * AIRSUSP_TEXT], safe[4 * AIRSUSP_TEXT];
    (void)resources;
    (void)visible;
    if (!functions) return NULL;
    instantiate_problem(type, guid, problem, sizeof problem);
    if (problem[0]) {
        double_percent(problem, safe, sizeof safe);  /* a host's GUID may hold a '%' */
        if (functions->logger)
            functions->logger(functions->componentEnvironment, name ? name : "", fmi2Error, "logStatusError", safe);
        return NULL;
    }
    c = (instance *)calloc(1, sizeof *c);
    if (!c) return NULL;
    c->name = (char *)malloc(strlen(name ? name : "") + 1);
    if (!c->name) {
        free(c);
        return NULL;
    }
    strcpy(c->name, name ? name : "");
    c->cb = *functions;
    c->logging_on = loggingOn;
    c->sm = FMI2SM_INSTANTIATED;
    c->me = type == fmi2ModelExchange;
    for (i = 0; i < AIRSUSP_N_VARIABLES; i++) c->out_index[i] = AIRSUSP_VARIABLES[i].index;
    for (i = 0; i < AIRSUSP_N_OUTPUT_NAMES; i++)
        if (AIRSUSP_OUTPUT_RANGED[i]) c->ranged[c->n_ranged++] = i;
    set_defaults(c);
    return c;
}

void fmi2FreeInstance(fmi2Component component) {
    instance *c = (instance *)component;
    if (!c || !allowed(c, FMI2SM_ALLOWED_FreeInstance, "fmi2FreeInstance")) return;
    free(c->name);
    free(c);
}

fmi2Status fmi2SetDebugLogging(fmi2Component component, fmi2Boolean loggingOn, size_t n, const fmi2String cats[]) {
    size_t i;
    BEGIN(SetDebugLogging);
    REQUIRE(n == 0 || cats, SetDebugLogging, FMI2MSG_NULL_CATEGORIES);
    for (i = 0; i < n; i++)
        if (!fmi2msg_known_category(cats[i]))
            return refuse(c, FMI2MSG_CATEGORY, (unsigned long)i, cats[i] ? cats[i] : "(null)");
    c->logging_on = loggingOn;
    return finish(c, FMI2SM_CALL_OTHER, fmi2OK);
}

fmi2Status fmi2SetupExperiment(fmi2Component component, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    char a[40], b[40];
    BEGIN(SetupExperiment);
    fmi2msg_repr(startTime, a, sizeof a);
    if (!isfinite(startTime)) return refuse(c, FMI2MSG_START_TIME, a);
    fmi2msg_repr(stopTime, b, sizeof b);
    if (stopTimeDefined && !(stopTime >= startTime)) return refuse(c, FMI2MSG_STOP_TIME, b, a);
    /* co-simulation: the host's relative tolerance, if it gives one, replaces the nonlinear sub-steps' default
       (assembly_init); Model Exchange has no sub-steps (the host integrates) */
    c->s.tolerance = 0.0;
    if (toleranceDefined && !c->me) {
        char num[64], text[AIRSUSP_TEXT];
        if (!AIRSUSP_RULE_TOLERANCE_HOLDS(tolerance)) {
            airsusp_format_number(tolerance, num, sizeof num);
            airsusp_violation_text(text, sizeof text, "tolerance", num, "1", AIRSUSP_RULE_TOLERANCE_TEXT);
            return refuse(c, "fmi2SetupExperiment: %s", text);
        }
        c->s.tolerance = tolerance;
    }
    c->s.time = startTime;
    c->stop_defined = stopTimeDefined ? 1 : 0;
    c->stop_time = stopTime;
    return finish(c, FMI2SM_CALL_OTHER, fmi2OK);
}

fmi2Status fmi2EnterInitializationMode(fmi2Component component) {
    BEGIN(EnterInitializationMode);
    return finish(c, FMI2SM_CALL_ENTER_INITIALIZATION, fmi2OK);
}

fmi2Status fmi2ExitInitializationMode(fmi2Component component) {
    BEGIN(ExitInitializationMode);
    if (assemble(c, &c->model, 1)) {
        c->s.initialized = 1;
        c->out_valid = 0;
        input_holds(c, c->s.w, c->s.dw); /* an input set in initialization mode: refused now, kept */
        airsusp_update_mode(&c->model, c->s.w, c->s.dw); /* Model Exchange starts in the mode of the state */
    }
    return finish(c, c->me ? FMI2SM_CALL_EXIT_INITIALIZATION_ME : FMI2SM_CALL_EXIT_INITIALIZATION, fmi2OK);
}

fmi2Status fmi2Terminate(fmi2Component component) {
    BEGIN(Terminate);
    return finish(c, FMI2SM_CALL_TERMINATE, fmi2OK);
}

fmi2Status fmi2Reset(fmi2Component component) {
    BEGIN(Reset);
    set_defaults(c);
    return finish(c, FMI2SM_CALL_RESET, fmi2OK);
}

#include "fmi2_get_set.c"
#include "fmi2_fmu_state.c"

/* ------------------------------------------------------------------ FMI 2.0: input and output derivatives */
fmi2Status fmi2SetRealInputDerivatives(fmi2Component component, const fmi2ValueReference vr[], size_t n,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    BEGIN(SetRealInputDerivatives);
    (void)vr; (void)n; (void)order; (void)value;
    return refuse(c, FMI2MSG_NO_INPUT_DERIVATIVES);
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component component, const fmi2ValueReference vr[], size_t n,
                                        const fmi2Integer order[], fmi2Real value[]) {
    BEGIN(GetRealOutputDerivatives);
    (void)vr; (void)n; (void)order; (void)value;
    return refuse(c, FMI2MSG_NO_OUTPUT_DERIVATIVES);
}

/* ------------------------------------------------------------------ FMI 2.0: stepping */
/* Warn once (fmi2Warning) when a laminar pipe carries a flow that is not laminar. */
static void check_validity(instance *c) {
    double flow, Re;
    char t[64], D[64], G[64];
    int i;
    if (c->s.re_warned || c->s.params.resistance != AIRSUSP_RESISTANCE_LAMINAR || AIRSUSP_KIND ==
        AIRSUSP_PASSIVE_QUARTER_CAR || !outputs(c) || !c->out_valid)
        return;
    for (i = 0; i < c->model.n_outputs; i++)
        if (strcmp(c->model.output_names[i], "m_flow") == 0) break;
    flow = c->out[i];
    Re = laminar_pipe_reynolds(&c->model.net.links[0].law, flow);
    if (Re > AIRSUSP_RE_LAMINAR) {
        c->s.re_warned = 1;
        airsusp_repr(c->s.time, t, sizeof t);
        airsusp_repr(c->s.params.D, D, sizeof D);
        airsusp_repr(flow, G, sizeof G);
        report(c, fmi2Warning, 0, "at t = %s s the laminar pipe (D = %s m) carries m_flow = %s kg/s, Reynolds number "
               "%.4g > %g: Eq. 8 assumes laminar flow; results go on but the resistance law is out of its range (a "
               "bundle of capillaries realizes the same R laminarly)", t, D, G, Re, AIRSUSP_RE_LAMINAR);
    }
}

fmi2Status fmi2DoStep(fmi2Component component, fmi2Real t, fmi2Real h, fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    airsusp_error err;
    airsusp_code rc;
    char t0[64], t1[64];
    BEGIN(DoStep);
    (void)noSetFMUStatePriorToCurrentPoint;
    if (c->s.failed) {
        report(c, fmi2Error, 0, "fmi2DoStep refused: the instance is in the error state (%s); call fmi2Reset",
               c->s.failed_text);
        return finish(c, FMI2SM_CALL_DO_STEP, fmi2Error);
    }
    if (!c->s.initialized) {
        report(c, fmi2Error, 1, "fmi2DoStep before fmi2ExitInitializationMode");
        return finish(c, FMI2SM_CALL_DO_STEP, fmi2Error);
    }
    /* the usual t == now first: the tolerance's ldexp costs more than the rest of the check */
    if (!((t == c->s.time && isfinite(t)) || fabs(t - c->s.time) <= fmi2msg_time_tolerance(c->s.time))) {
        char text[512];
        fmi2msg_step_time(text, sizeof text, t, c->s.time);
        return refuse(c, "%s", text);
    }
    {
        char text[512];
        if (fmi2msg_past_stop(text, sizeof text, c->stop_defined, c->stop_time, t + h)) return refuse(c, "%s", text);
    }
    assembly_set_time(&c->model, t); /* a road follows the master's clock, not a sum of step sizes */
    rc = assembly_step(&c->model, h, c->s.w, c->s.dw, &err);
    if (rc != AIRSUSP_OK) {   /* a step size the rule refuses has no end: its message is at the step's start */
        airsusp_repr(t, t0, sizeof t0);
        airsusp_repr(isfinite(h) && h > 0.0 ? t + h : t, t1, sizeof t1);
    }
    if (rc == AIRSUSP_INTEGRATION_ERROR) {
        report(c, fmi2Discard, 0, "step [%s, %s] s discarded: %s; retry with a smaller communication step", t0, t1,
               err.text);
        return finish(c, FMI2SM_CALL_DO_STEP, fmi2Discard);
    }
    if (rc != AIRSUSP_OK) {
        report(c, fmi2Error, 1, "at t = %s s: %s", t1, err.text);
        return finish(c, FMI2SM_CALL_DO_STEP, fmi2Error);
    }
    c->s.time = t + h;
    /* the input now is the end of the ramp used over the step, until the master sets a new one */
    c->s.w = c->s.w + c->s.dw * h;
    c->out_valid = 0;
    watch_outputs(c);
    check_validity(c);
    return finish(c, FMI2SM_CALL_DO_STEP, fmi2OK);
}

fmi2Status fmi2CancelStep(fmi2Component component) {
    BEGIN(CancelStep);
    return finish(c, FMI2SM_CALL_CANCEL_STEP, fmi2OK);
}

/* Steps are synchronous: only the last successful time and the terminated flag have a value. */
static fmi2Status no_status(instance *c, const char *function, fmi2StatusKind s) {
    report(c, fmi2Discard, 0, FMI2MSG_STATUS_KIND, function, (int)s);
    return finish(c, FMI2SM_CALL_OTHER, fmi2Discard);
}

fmi2Status fmi2GetStatus(fmi2Component component, const fmi2StatusKind s, fmi2Status *value) {
    BEGIN(GetStatus);
    REQUIRE(value, GetStatus, FMI2MSG_NULL_VALUE);
    return no_status(c, "fmi2GetStatus", s);
}

fmi2Status fmi2GetRealStatus(fmi2Component component, const fmi2StatusKind s, fmi2Real *value) {
    BEGIN(GetRealStatus);
    REQUIRE(value, GetRealStatus, FMI2MSG_NULL_VALUE);
    if (s != fmi2LastSuccessfulTime) return no_status(c, "fmi2GetRealStatus", s);
    *value = c->s.time;
    return finish(c, FMI2SM_CALL_OTHER, fmi2OK);
}

fmi2Status fmi2GetIntegerStatus(fmi2Component component, const fmi2StatusKind s, fmi2Integer *value) {
    BEGIN(GetIntegerStatus);
    REQUIRE(value, GetIntegerStatus, FMI2MSG_NULL_VALUE);
    return no_status(c, "fmi2GetIntegerStatus", s);
}

fmi2Status fmi2GetBooleanStatus(fmi2Component component, const fmi2StatusKind s, fmi2Boolean *value) {
    BEGIN(GetBooleanStatus);
    REQUIRE(value, GetBooleanStatus, FMI2MSG_NULL_VALUE);
    if (s != fmi2Terminated) return no_status(c, "fmi2GetBooleanStatus", s);
    *value = fmi2False; /* the FMU never asks to end the simulation: a discarded step can be retried shorter */
    return finish(c, FMI2SM_CALL_OTHER, fmi2OK);
}

fmi2Status fmi2GetStringStatus(fmi2Component component, const fmi2StatusKind s, fmi2String *value) {
    BEGIN(GetStringStatus);
    REQUIRE(value, GetStringStatus, FMI2MSG_NULL_VALUE);
    return no_status(c, "fmi2GetStringStatus", s);
}

/* ------------------------------------------------------------------ FMI 2.0: Model Exchange */
#include "fmi2_me.c"
