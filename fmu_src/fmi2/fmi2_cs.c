/*
 * The FMI 2.0 layer of the native airsusp FMUs: co-simulation, the twin of the Python slave
 * (airsusp_slave.py), and Model Exchange (fmi2_me.c, included at the end: one instance serves either). It keeps the FMI calling sequence (the shared table fmi2_state_machine.h),
 * the instance's values and the FMU state; the model is airsusp_model.h, which knows no FMI.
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
    fmi2Status worst;       /* worst status logged during the current call */
    saved_state s;
    airsusp_assembly model; /* built from s.params at fmi2ExitInitializationMode */
    int out_index[AIRSUSP_MAX_VARIABLES];
    double out[AIRSUSP_MAX_OUTPUTS];
    int out_valid;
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

/* Log a message with status; errors are latched (the first one is kept) unless latch is 0. */
static void report(instance *c, fmi2Status status, int latch, const char *fmt, ...) {
    char text[2 * AIRSUSP_TEXT], safe[4 * AIRSUSP_TEXT];
    size_t i, j = 0;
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
    /* the text goes to the host as the logger's format string: no conversion may be left in it */
    for (i = 0; text[i] && j + 9 < sizeof safe; i++) {
        if (text[i] == '%') {
            memcpy(safe + j, " percent", 8);
            j += 8;
        } else {
            safe[j++] = text[i];
        }
    }
    safe[j] = '\0';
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

/* ------------------------------------------------------------------ values */
static double *param_real(instance *c, const variable *v) { return (double *)((char *)&c->s.params + v->offset); }
static int *param_int(instance *c, const variable *v) { return (int *)((char *)&c->s.params + v->offset); }

#define VAR_STRING 3 /* no variable has it: every reference of a String call is refused */

/* Is vr a reference the call may use: a variable of `type`, settable when `setting`? */
static int reference_ok(fmi2ValueReference vr, int type, int setting) {
    const variable *v = AIRSUSP_IS_VR(vr) ? &AIRSUSP_VARIABLES[vr] : NULL;
    return v && (int)v->type == type && !(setting && v->causality == CAUSALITY_OUTPUT) &&
           !(setting && v->causality >= CAUSALITY_STATE);
}

/* The message naming every bad reference in vr, worded as the Python slave's (its VR_MESSAGES,
   generated into airsusp_interface.h). */
static void report_references(instance *c, const fmi2ValueReference vr[], size_t n, int type, const char *function,
                              int setting) {
    static const char *const A_TYPE[] = {"a Real", "an Integer", "a Boolean", "a String"};
    char text[2 * AIRSUSP_TEXT], one[256];
    size_t i;
    int bad = 0;
    snprintf(text, sizeof text, "%s: ", function);
    for (i = 0; i < n; i++) {
        const variable *v = AIRSUSP_IS_VR(vr[i]) ? &AIRSUSP_VARIABLES[vr[i]] : NULL;
        if (!v)
            snprintf(one, sizeof one, AIRSUSP_VR_UNKNOWN, vr[i], AIRSUSP_LAST_VR);
        else if ((int)v->type != type)
            snprintf(one, sizeof one, AIRSUSP_VR_TYPE, vr[i], v->name, A_TYPE[v->type], A_TYPE[type]);
        else if (setting && v->causality == CAUSALITY_OUTPUT)
            snprintf(one, sizeof one, AIRSUSP_VR_OUTPUT, vr[i], v->name);
        else if (setting && v->causality >= CAUSALITY_STATE)
            snprintf(one, sizeof one, FMI2MSG_NOT_SETTABLE, vr[i], v->name,
                     v->causality == CAUSALITY_STATE ? "continuous state" : "state derivative");
        else
            continue;
        if (bad++) strncat(text, "; ", sizeof text - strlen(text) - 1);
        strncat(text, one, sizeof text - strlen(text) - 1);
    }
    report(c, fmi2Error, 0, "%s", text);
}

/* 1 when every reference in vr is a variable of `type` (settable, if `setting`); otherwise one message
   naming every bad reference and nothing is read or set. The message is formatted only when a reference
   is bad: formatting it costs more than a linearized step, and a host calls this twice per step. */
static int check_references(instance *c, const fmi2ValueReference vr[], size_t n, int type, const char *function,
                            int setting) {
    size_t i;
    for (i = 0; i < n; i++)
        if (!reference_ok(vr[i], type, setting)) {
            report_references(c, vr, n, type, function, setting);
            return 0;
        }
    return 1;
}

/* Every broken rule of the current parameters (field rules, then the design's cross-field rules,
   then a quarter-car's levelling), in the order the Python dataclasses report them. */
static void parameter_violations(const airsusp_params *p, airsusp_violations *out) {
    airsusp_violations common;
    char num[64];
    int i, pass;
    out->n = 0;
    common.n = 0;
    for (pass = 1; pass >= 0; pass--)
        for (i = 0; i < AIRSUSP_N_VARIABLES; i++) {
            const variable *v = &AIRSUSP_VARIABLES[i];
            double x;
            if (v->causality != CAUSALITY_PARAMETER || v->rule < 0 || v->in_design != pass) continue;
            if (v->type == VAR_INTEGER) {
                int k = *(const int *)((const char *)p + v->offset);
                if (airsusp_rule_holds(v->rule, (double)k, p)) continue;
                snprintf(num, sizeof num, "%d", k);
            } else {
                x = *(const double *)((const char *)p + v->offset);
                if (isfinite(x) && airsusp_rule_holds(v->rule, x, p)) continue;
                airsusp_format_number(x, num, sizeof num);
            }
            violations_add(pass ? out : &common, v->name, num, v->unit, AIRSUSP_RULE_TEXT[v->rule]);
        }
    if (out->n == 0) params_cross_checks(AIRSUSP_DESIGN, p, out);
    for (i = 0; i < common.n && out->n < AIRSUSP_MAX_VIOLATIONS; i++)
        memcpy(out->text[out->n++], common.text[i], AIRSUSP_TEXT);
    if (out->n == 0 && (AIRSUSP_KIND == AIRSUSP_QUARTER_CAR || AIRSUSP_KIND == AIRSUSP_QUARTER_CAR2))
        levelling_violations(AIRSUSP_DESIGN, p, out);
}

/* Build a model from the current parameters into m; report every violation and return 0 if invalid. */
static int assemble(instance *c, airsusp_assembly *m, int latch) {
    airsusp_violations *v = (airsusp_violations *)malloc(sizeof *v);
    int i, ok;
    if (!v) {
        report(c, fmi2Error, latch, "out of memory checking the parameters");
        return 0;
    }
    parameter_violations(&c->s.params, v);
    for (i = 0; i < v->n; i++) report(c, fmi2Error, latch, "%s", v->text[i]);
    ok = v->n == 0;
    free(v);
    if (ok) {
        assembly_init(m, AIRSUSP_KIND, AIRSUSP_DESIGN, &c->s.params);
        assembly_set_time(m, c->s.time);
    }
    /* the modelDescription declares the continuous states of thermal = false (a fixed number): a model with
       more (the energy balance's second state per chamber) is refused rather than let the host's arrays of
       the declared size be read or written past their end */
    if (ok && c->me && airsusp_n_states(m) != AIRSUSP_N_STATES) {
        report(c, fmi2Error, latch, "thermal = true is co-simulation only: Model Exchange declares %d continuous "
               "states (thermal = false), this model has %d", AIRSUSP_N_STATES, airsusp_n_states(m));
        ok = 0;
    }
    return ok;
}

static void check_input_now(instance *c) {
    airsusp_error err;
    if (assembly_check_inputs(&c->model, c->s.w, c->s.dw, &err) != AIRSUSP_OK) report(c, fmi2Error, 1, "%s", err.text);
}

/* Warn (fmi2Warning) of every ranged output of c->out that just left its declared range (physics.outputs):
   once per excursion, again only after it came back into its range. */
static void report_excursions(instance *c) {
    char t[64], v[64];
    int k;
    for (k = 0; k < c->n_ranged; k++) { /* the others are never out of their range (-inf, inf) */
        int i = c->ranged[k];
        double x = c->out[i];
        int out = isfinite(x) && (x < AIRSUSP_OUTPUT_MIN[i] || x > AIRSUSP_OUTPUT_MAX[i]);
        if (out && !c->s.out_of_range[i]) {
            airsusp_format_number(c->s.time, t, sizeof t);
            airsusp_format_number(x, v, sizeof v);
            report(c, fmi2Warning, 0, AIRSUSP_EXCURSION_FORMAT, t, AIRSUSP_OUTPUT_NAMES[i], v, AIRSUSP_OUTPUT_UNITS[i],
                   AIRSUSP_OUTPUT_RANGE_TEXT[i], c->model.linearized ? AIRSUSP_REASON_LINEARIZED : AIRSUSP_REASON_NONLINEAR);
        }
        c->s.out_of_range[i] = (unsigned char)out;
    }
}

/* Evaluate the outputs after a step when some declare a range, so the step reports an excursion; a
   failure to evaluate them is left to the read that needs them (it reports it with fmi2Error). */
static void watch_outputs(instance *c) {
    airsusp_error err;
    int i;
    if (!c->n_ranged || assembly_outputs(&c->model, c->s.w, c->s.dw, c->out, &err) != AIRSUSP_OK) return;
    for (i = 0; i < AIRSUSP_N_OUTPUT_NAMES; i++)
        if (!isfinite(c->out[i])) return;
    c->out_valid = 1;
    report_excursions(c);
}

/* Report the outputs of c->out that are not finite (with fmi2Error); 0 when all are finite. */
static int report_not_finite(instance *c, const char *w_unit, const char *dw_unit) {
    char bad[512], w[64], dw[64], t[64];
    int i;
    bad[0] = '\0';
    for (i = 0; i < AIRSUSP_N_OUTPUT_NAMES; i++) {
        if (!isfinite(c->out[i])) {
            if (bad[0]) strncat(bad, ", ", sizeof bad - strlen(bad) - 1);
            strncat(bad, AIRSUSP_OUTPUT_NAMES[i], sizeof bad - strlen(bad) - 1);
        }
    }
    if (!bad[0]) return 0;
    airsusp_repr(c->s.time, t, sizeof t);
    airsusp_repr(c->s.w, w, sizeof w);
    airsusp_repr(c->s.dw, dw, sizeof dw);
    report(c, fmi2Error, 1, "outputs %s are not finite at t = %s s for %s = %s %s, %s = %s %s: the inputs are "
           "beyond any physical range (rule: every output is finite)", bad, t, AIRSUSP_INPUT_NAMES[0], w, w_unit,
           AIRSUSP_INPUT_NAMES[1], dw, dw_unit);
    return 1;
}

/* The outputs at the current state, computed when c->out is not valid (see outputs). */
static int compute_outputs(instance *c) {
    airsusp_error err;
    airsusp_assembly *m = &c->model;
    int ok = 1;
    char t[64];
    const char *w_unit, *dw_unit;
    if (!c->s.initialized) {
        m = (airsusp_assembly *)malloc(sizeof *m);
        if (!m || !assemble(c, m, 0)) {
            free(m);
            return 0;
        }
    }
    if (assembly_outputs(m, c->s.w, c->s.dw, c->out, &err) != AIRSUSP_OK) {
        airsusp_repr(c->s.time, t, sizeof t);
        report(c, fmi2Error, 1, "outputs at t = %s s: %s", t, err.text);
        ok = 0;
    }
    w_unit = m->input_units[0]; /* static strings: valid after m is freed */
    dw_unit = m->input_units[1];
    if (m != &c->model) free(m);
    if (!ok) return 0;
    if (report_not_finite(c, w_unit, dw_unit)) return 1; /* not cached: every read reports again */
    c->out_valid = 1;
    if (c->s.initialized) report_excursions(c);
    return 1;
}

/* The outputs at the current state; before initialization those of the static state of the
   parameters set so far. Returns 0 (with the problem reported) when they cannot be computed. The outputs
   stay valid until an input, a parameter or the state changes (the host reads them once per step). */
static int outputs(instance *c) { return c->out_valid || compute_outputs(c); }

static void set_defaults(instance *c) {
    memset(&c->s, 0, sizeof c->s);
    airsusp_default_params(&c->s.params);
    c->out_valid = 0;
}

/* ------------------------------------------------------------------ FMI 2.0: platform, life cycle */
const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String resources,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible, fmi2Boolean loggingOn) {
    instance *c;
    int i;
    const char *problem = NULL, *own_guid = "";
    (void)resources;
    (void)visible;
    if (!functions) return NULL;
    if (type != fmi2CoSimulation && type != fmi2ModelExchange)
        problem = "has co-simulation and Model Exchange: fmi2Type must be fmi2CoSimulation or fmi2ModelExchange";
    else if (!guid || strcmp(guid, AIRSUSP_GUID) != 0) {
        problem = "was given a GUID that is not its own ";
        own_guid = AIRSUSP_GUID;
    }
    if (problem) {
        if (functions->logger)
            functions->logger(functions->componentEnvironment, name ? name : "", fmi2Error, "logStatusError",
                              "%s %s%s", AIRSUSP_MODEL_IDENTIFIER, problem, own_guid);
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
    (void)toleranceDefined;
    (void)tolerance;
    fmi2msg_repr(startTime, a, sizeof a);
    if (!isfinite(startTime)) return refuse(c, FMI2MSG_START_TIME, a);
    fmi2msg_repr(stopTime, b, sizeof b);
    if (stopTimeDefined && !(stopTime >= startTime)) return refuse(c, FMI2MSG_STOP_TIME, b, a);
    c->s.time = startTime;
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
        check_input_now(c);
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

/* ------------------------------------------------------------------ FMI 2.0: get */
static int me_get_real(instance *c, const variable *v, double *out);

static int get_real(instance *c, const variable *v, double *out) {
    if (v->causality >= CAUSALITY_STATE) return me_get_real(c, v, out);
    if (v->causality == CAUSALITY_PARAMETER) *out = *param_real(c, v);
    else if (v->causality == CAUSALITY_INPUT) *out = c->s.input_values[v->index];
    else if (outputs(c)) *out = c->out[c->out_index[v - AIRSUSP_VARIABLES]];
    else *out = NAN;
    return 1;
}

fmi2Status fmi2GetReal(fmi2Component component, const fmi2ValueReference vr[], size_t n, fmi2Real value[]) {
    size_t i;
    BEGIN(GetReal);
    REQUIRE(n == 0 || (vr && value), GetReal, FMI2MSG_NULL_VALUES);
    if (!check_references(c, vr, n, VAR_REAL, "fmi2GetReal", 0)) {
        for (i = 0; i < n; i++) value[i] = NAN;
        return finish(c, FMI2SM_CALL_OTHER, fmi2OK);
    }
    for (i = 0; i < n; i++) get_real(c, &AIRSUSP_VARIABLES[vr[i]], &value[i]);
    return finish(c, FMI2SM_CALL_OTHER, fmi2OK);
}

fmi2Status fmi2GetInteger(fmi2Component component, const fmi2ValueReference vr[], size_t n, fmi2Integer value[]) {
    size_t i;
    BEGIN(GetInteger);
    REQUIRE(n == 0 || (vr && value), GetInteger, FMI2MSG_NULL_VALUES);
    if (!check_references(c, vr, n, VAR_INTEGER, "fmi2GetInteger", 0)) {
        for (i = 0; i < n; i++) value[i] = 0;
        return finish(c, FMI2SM_CALL_OTHER, fmi2OK);
    }
    for (i = 0; i < n; i++) value[i] = *param_int(c, &AIRSUSP_VARIABLES[vr[i]]);
    return finish(c, FMI2SM_CALL_OTHER, fmi2OK);
}

fmi2Status fmi2GetBoolean(fmi2Component component, const fmi2ValueReference vr[], size_t n, fmi2Boolean value[]) {
    size_t i;
    BEGIN(GetBoolean);
    REQUIRE(n == 0 || (vr && value), GetBoolean, FMI2MSG_NULL_VALUES);
    if (!check_references(c, vr, n, VAR_BOOLEAN, "fmi2GetBoolean", 0)) {
        for (i = 0; i < n; i++) value[i] = fmi2False;
        return finish(c, FMI2SM_CALL_OTHER, fmi2OK);
    }
    for (i = 0; i < n; i++) {
        const variable *v = &AIRSUSP_VARIABLES[vr[i]];
        if (v->causality == CAUSALITY_OUTPUT) { /* lift_off: the Python slave's output != 0.0 */
            double x;
            get_real(c, v, &x);
            value[i] = x != 0.0 ? fmi2True : fmi2False;
        } else {
            value[i] = *param_int(c, v) ? fmi2True : fmi2False;
        }
    }
    return finish(c, FMI2SM_CALL_OTHER, fmi2OK);
}

fmi2Status fmi2GetString(fmi2Component component, const fmi2ValueReference vr[], size_t n, fmi2String value[]) {
    size_t i;
    BEGIN(GetString);
    REQUIRE(n == 0 || (vr && value), GetString, FMI2MSG_NULL_VALUES);
    if (!check_references(c, vr, n, VAR_STRING, "fmi2GetString", 0))
        for (i = 0; i < n; i++) value[i] = "";
    return finish(c, FMI2SM_CALL_OTHER, fmi2OK);
}

/* ------------------------------------------------------------------ FMI 2.0: set */
/* The text of a value as the Python slave's messages show it ({value!r}). */
static void value_text(const variable *v, double x, char *buf, size_t n) {
    if (v->type == VAR_REAL) airsusp_repr(x, buf, n);
    else if (v->type == VAR_INTEGER) snprintf(buf, n, "%d", (int)x);
    else snprintf(buf, n, "%s", x != 0.0 ? "True" : "False");
}

/* The refusals a value meets before its own rule, as the Python slave's _set_value states them
   (the value is formatted only for a message: formatting costs more than a step). */
static int settable(instance *c, const variable *v, double x) {
    char num[64];
    if (c->s.failed) {
        report(c, fmi2Error, 0, "%s not set: the instance is in the error state (%s); call fmi2Reset", v->name,
               c->s.failed_text);
        return 0;
    }
    if (v->causality == CAUSALITY_PARAMETER && c->s.initialized) {
        value_text(v, x, num, sizeof num);
        report(c, fmi2Error, 1, "%s = %s %s refused: parameters are fixed after initialization; set them before "
               "fmi2ExitInitializationMode (or fmi2Reset first)", v->name, num, v->unit);
        return 0;
    }
    return 1;
}

static void set_real(instance *c, const variable *v, double x) {
    char num[64];
    if (!settable(c, v, x)) return;
    if (!isfinite(x)) {
        airsusp_repr(x, num, sizeof num);
        report(c, fmi2Error, 1, "%s = %s %s violates the rule: a finite number", v->name, num, v->unit);
        return;
    }
    c->out_valid = 0;
    if (v->causality == CAUSALITY_PARAMETER) {
        *param_real(c, v) = x;
        return;
    }
    c->s.input_values[v->index] = x;
    if (v->index == 0) c->s.w = x;
    else c->s.dw = x;
    if (c->s.initialized && v->index == 0) check_input_now(c);
}

fmi2Status fmi2SetReal(fmi2Component component, const fmi2ValueReference vr[], size_t n, const fmi2Real value[]) {
    size_t i;
    BEGIN(SetReal);
    REQUIRE(n == 0 || (vr && value), SetReal, FMI2MSG_NULL_VALUES);
    if (!check_references(c, vr, n, VAR_REAL, "fmi2SetReal", 1)) return finish(c, FMI2SM_CALL_OTHER, fmi2OK);
    for (i = 0; i < n; i++) set_real(c, &AIRSUSP_VARIABLES[vr[i]], value[i]);
    return finish(c, FMI2SM_CALL_OTHER, fmi2OK);
}

fmi2Status fmi2SetInteger(fmi2Component component, const fmi2ValueReference vr[], size_t n,
                          const fmi2Integer value[]) {
    size_t i;
    char num[32], text[AIRSUSP_TEXT];
    BEGIN(SetInteger);
    REQUIRE(n == 0 || (vr && value), SetInteger, FMI2MSG_NULL_VALUES);
    if (!check_references(c, vr, n, VAR_INTEGER, "fmi2SetInteger", 1)) return finish(c, FMI2SM_CALL_OTHER, fmi2OK);
    for (i = 0; i < n; i++) {
        const variable *v = &AIRSUSP_VARIABLES[vr[i]];
        if (!settable(c, v, (double)value[i])) continue;
        if (v->rule >= 0 && !airsusp_rule_holds(v->rule, (double)value[i], &c->s.params)) {
            snprintf(num, sizeof num, "%d", (int)value[i]);
            airsusp_violation_text(text, sizeof text, v->name, num, v->unit, AIRSUSP_RULE_TEXT[v->rule]);
            report(c, fmi2Error, 1, "%s", text);
            continue;
        }
        *param_int(c, v) = value[i];
        c->out_valid = 0;
    }
    return finish(c, FMI2SM_CALL_OTHER, fmi2OK);
}

fmi2Status fmi2SetBoolean(fmi2Component component, const fmi2ValueReference vr[], size_t n,
                          const fmi2Boolean value[]) {
    size_t i;
    BEGIN(SetBoolean);
    REQUIRE(n == 0 || (vr && value), SetBoolean, FMI2MSG_NULL_VALUES);
    if (!check_references(c, vr, n, VAR_BOOLEAN, "fmi2SetBoolean", 1)) return finish(c, FMI2SM_CALL_OTHER, fmi2OK);
    for (i = 0; i < n; i++) {
        const variable *v = &AIRSUSP_VARIABLES[vr[i]];
        if (!settable(c, v, value[i] ? 1.0 : 0.0)) continue;
        *param_int(c, v) = value[i] ? 1 : 0;
        c->out_valid = 0;
    }
    return finish(c, FMI2SM_CALL_OTHER, fmi2OK);
}

fmi2Status fmi2SetString(fmi2Component component, const fmi2ValueReference vr[], size_t n,
                         const fmi2String value[]) {
    BEGIN(SetString);
    REQUIRE(n == 0 || (vr && value), SetString, FMI2MSG_NULL_VALUES);
    (void)value;
    check_references(c, vr, n, VAR_STRING, "fmi2SetString", 1); /* this FMU has no String variable */
    return finish(c, FMI2SM_CALL_OTHER, fmi2OK);
}

/* ------------------------------------------------------------------ FMI 2.0: FMU state */
static void save(const instance *c, saved_state *s) {
    *s = c->s;
    memcpy(s->y, c->model.y, sizeof s->y);
    s->h_try = c->model.h_try;
    s->mode = c->model.mode;
    s->sm = c->sm;
}

/* Restore a saved state: the model is rebuilt from the saved parameters, then given the saved state.
   The calling-sequence state goes back with it (a state saved before initialization is not
   initialized; one saved after an error keeps that error; a master that rolls back after an
   fmi2Discard can step again). */
static void restore(instance *c, const saved_state *s) {
    int i;
    c->s = *s;
    for (i = 0; i < AIRSUSP_N_OUTPUT_NAMES; i++) /* an output without a range is never out of it */
        if (!AIRSUSP_OUTPUT_RANGED[i]) c->s.out_of_range[i] = 0;
    c->sm = s->sm;
    c->out_valid = 0;
    if (c->s.initialized) {
        assembly_init(&c->model, AIRSUSP_KIND, AIRSUSP_DESIGN, &c->s.params);
        memcpy(c->model.y, s->y, sizeof s->y);
        c->model.h_try = s->h_try;
        c->model.mode = s->mode;
    }
}

fmi2Status fmi2GetFMUstate(fmi2Component component, fmi2FMUstate *state) {
    fmu_state *st;
    BEGIN(GetFMUstate);
    REQUIRE(state, GetFMUstate, FMI2MSG_NULL_STATE);
    st = (fmu_state *)*state;
    if (st && st->magic != STATE_MAGIC) return refuse(c, FMI2MSG_NOT_A_STATE_TO_OVERWRITE);
    if (!st) st = (fmu_state *)calloc(1, sizeof *st);
    if (!st) return refuse(c, FMI2MSG_OUT_OF_MEMORY, "fmi2GetFMUstate");
    st->magic = STATE_MAGIC;
    save(c, &st->s);
    *state = st;
    return finish(c, FMI2SM_CALL_OTHER, fmi2OK);
}

/* the state behind a host's FMUstate, or NULL when it is not one of this FMU (NULL, freed, garbage) */
static fmu_state *own_state(fmi2FMUstate state) {
    fmu_state *st = (fmu_state *)state;
    return st && st->magic == STATE_MAGIC ? st : NULL;
}

fmi2Status fmi2SetFMUstate(fmi2Component component, fmi2FMUstate state) {
    const fmu_state *st = own_state(state);
    BEGIN(SetFMUstate);
    if (!st) return refuse(c, FMI2MSG_NOT_A_STATE, "fmi2SetFMUstate");
    restore(c, &st->s);
    return finish(c, FMI2SM_CALL_OTHER, fmi2OK);
}

fmi2Status fmi2FreeFMUstate(fmi2Component component, fmi2FMUstate *state) {
    fmu_state *st;
    BEGIN(FreeFMUstate);
    if (!state || !*state) return finish(c, FMI2SM_CALL_OTHER, fmi2OK); /* the standard: a NULL state is ignored */
    st = own_state(*state);
    if (!st) return refuse(c, FMI2MSG_NOT_A_STATE, "fmi2FreeFMUstate");
    st->magic = 0;
    free(st);
    *state = NULL;
    return finish(c, FMI2SM_CALL_OTHER, fmi2OK);
}

/* the hash of this FMU's GUID, which a serialized state carries */
static uint64_t guid_hash(void) { return airsusp_guid_hash(AIRSUSP_GUID); }

fmi2Status fmi2SerializedFMUstateSize(fmi2Component component, fmi2FMUstate state, size_t *size) {
    BEGIN(SerializedFMUstateSize);
    if (!own_state(state)) return refuse(c, FMI2MSG_NOT_A_STATE, "fmi2SerializedFMUstateSize");
    REQUIRE(size, SerializedFMUstateSize, FMI2MSG_NULL_SIZE);
    *size = sizeof(airsusp_serial_header) + sizeof(saved_state);
    return finish(c, FMI2SM_CALL_OTHER, fmi2OK);
}

fmi2Status fmi2SerializeFMUstate(fmi2Component component, fmi2FMUstate state, fmi2Byte bytes[], size_t size) {
    const fmu_state *st = own_state(state);
    airsusp_serial_header hd;
    const size_t need = sizeof hd + sizeof(saved_state);
    BEGIN(SerializeFMUstate);
    if (!st) return refuse(c, FMI2MSG_NOT_A_STATE, "fmi2SerializeFMUstate");
    REQUIRE(bytes, SerializeFMUstate, FMI2MSG_NULL_BYTES);
    if (size < need) return refuse(c, FMI2MSG_SHORT_BUFFER, (unsigned long)size, (unsigned long)need);
    hd = airsusp_serial_header_of(st->s.sm, st->s.time, st->s.time, guid_hash(), &st->s, sizeof st->s);
    memcpy(bytes, &hd, sizeof hd);
    memcpy(bytes + sizeof hd, &st->s, sizeof st->s);
    return finish(c, FMI2SM_CALL_OTHER, fmi2OK);
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component component, const fmi2Byte bytes[], size_t size,
                                   fmi2FMUstate *state) {
    airsusp_serial_header hd;
    fmu_state *st;
    const char *problem;
    BEGIN(DeSerializeFMUstate);
    REQUIRE(state, DeSerializeFMUstate, FMI2MSG_NULL_STATE);
    problem = airsusp_serial_problem(bytes, size, guid_hash(), &hd);
    if (!problem && hd.size != sizeof(saved_state)) problem = "a state of another version of this FMU";
    if (problem) return refuse(c, FMI2MSG_NOT_SERIALIZED, (unsigned long)size, problem);
    st = (fmu_state *)calloc(1, sizeof *st);
    if (!st) return refuse(c, FMI2MSG_OUT_OF_MEMORY, "fmi2DeSerializeFMUstate");
    st->magic = STATE_MAGIC;
    memcpy(&st->s, bytes + sizeof hd, sizeof st->s);
    *state = st;
    return finish(c, FMI2SM_CALL_OTHER, fmi2OK);
}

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
    assembly_set_time(&c->model, t); /* a road follows the master's clock, not a sum of step sizes */
    rc = assembly_step(&c->model, h, c->s.w, c->s.dw, &err);
    if (rc != AIRSUSP_OK) {
        airsusp_repr(t, t0, sizeof t0);
        airsusp_repr(t + h, t1, sizeof t1);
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
