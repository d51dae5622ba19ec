/*
 * The native FMI 2.0 layer's fmi2Get* and fmi2Set* calls: each value reference checked against the generated
 * table, each value against its variable's rule (named with its value, unit and rule when refused).
 * fmi2_cs.c includes this file (one translation unit); it is in sources/ but not a <SourceFiles> entry.
 */
/* ------------------------------------------------------------------ FMI 2.0: get */
static int me_get_real(instance *c, const variable *v, double *out);

/* outputs(), computed (and a problem reported) once per fmi2GetReal call however many outputs it reads: a host's
   log gets one message, not one per variable */
static int read_outputs(instance *c) {
    if (!c->reading) return outputs(c);
    if (c->read == 0) c->read = outputs(c) ? 1 : -1;
    return c->read > 0;
}

static int get_real(instance *c, const variable *v, double *out) {
    if (v->causality >= CAUSALITY_STATE) return me_get_real(c, v, out);
    if (v->causality == CAUSALITY_PARAMETER) *out = *param_real(c, v);
    else if (v->causality == CAUSALITY_INPUT) *out = c->s.input_values[v->index];
    else if (read_outputs(c)) *out = c->out[c->out_index[v - AIRSUSP_VARIABLES]];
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
    c->reading = 1;
    c->read = 0;
    for (i = 0; i < n; i++) get_real(c, &AIRSUSP_VARIABLES[vr[i]], &value[i]);
    c->reading = 0;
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

/* Whether a message shows a value's unit: not the dimensionless "1" (airsusp_violation_text's rule) */
static int dimensioned(const char *unit) { return unit && unit[0] && strcmp(unit, "1") != 0; }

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
        report(c, fmi2Error, 1, "%s = %s%s%s refused: parameters are fixed after initialization; set them before "
               "fmi2ExitInitializationMode (or fmi2Reset first)", v->name, num, dimensioned(v->unit) ? " " : "",
               dimensioned(v->unit) ? v->unit : "");
        return 0;
    }
    return 1;
}

static void set_real(instance *c, const variable *v, double x) {
    char num[64];
    if (!settable(c, v, x)) return;
    if (!isfinite(x)) {
        airsusp_repr(x, num, sizeof num);
        char text[AIRSUSP_TEXT];
        airsusp_violation_text(text, sizeof text, v->name, num, v->unit, "a finite number");
        report(c, fmi2Error, 1, "%s", text);
        return;
    }
    if (v->causality == CAUSALITY_PARAMETER) {
        c->out_valid = 0;
        *param_real(c, v) = x;
        return;
    }
    /* an input the model refuses now (the stroke rule) is not taken: the input keeps its value */
    if (c->s.initialized && v->index == 0 && !input_holds(c, x, c->s.dw)) return;
    c->out_valid = 0;
    c->s.input_values[v->index] = x;
    if (v->index == 0) c->s.w = x;
    else c->s.dw = x;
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
