/*
 * The native FMI 2.0 layer's values: which references a call may use, the parameters' rules, the model
 * assembled from the instance's values, the outputs computed and watched against their declared ranges,
 * the defaults. fmi2_cs.c includes this file (one translation unit: the instance and the generated tables
 * are its); it is in sources/ but not a <SourceFiles> entry.
 */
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

/* The model of the saved parameters, sub-stepping to the host's tolerance when it set one (fmi2SetupExperiment) */
static void init_model(instance *c, airsusp_assembly *m) {
    assembly_init(m, AIRSUSP_KIND, AIRSUSP_DESIGN, &c->s.params);
    if (c->s.tolerance > 0.0) m->rtol = c->s.tolerance;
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
        init_model(c, m);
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

/* 1 when the model takes the inputs w, dw at its state; else the refusal is reported (fmi2Error) and 0 */
static int input_holds(instance *c, double w, double dw) {
    airsusp_error err;
    if (assembly_check_inputs(&c->model, w, dw, &err) == AIRSUSP_OK) return 1;
    report(c, fmi2Error, 1, "%s", err.text);
    return 0;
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

/* Model Exchange after initialization: the state is the integrator's, maybe a trial it will retry shorter, so
   outputs that cannot be computed there are fmi2Discard, as the derivatives are (the instance stays usable) */
static int at_trial_state(const instance *c) { return c->me && c->s.initialized; }

/* Report the outputs of c->out that are not finite (with fmi2Error, or fmi2Discard at a trial state);
   0 when all are finite. */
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
    if (at_trial_state(c))
        report(c, fmi2Discard, 0, "outputs %s are not finite at t = %s s for %s = %s %s, %s = %s %s at the states "
               "set (rule: every output is finite); the integrator may retry a shorter step", bad, t,
               AIRSUSP_INPUT_NAMES[0], w, w_unit, AIRSUSP_INPUT_NAMES[1], dw, dw_unit);
    else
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
    /* before initialization the inputs set so far are checked too (a road past the stroke gave a pressure below
       0 Pa with fmi2OK); after it, setting them checked them (input_holds) */
    if ((!c->s.initialized && assembly_check_inputs(m, c->s.w, c->s.dw, &err) != AIRSUSP_OK) ||
        assembly_outputs(m, c->s.w, c->s.dw, c->out, &err) != AIRSUSP_OK) {
        airsusp_repr(c->s.time, t, sizeof t);
        if (at_trial_state(c))
            report(c, fmi2Discard, 0, "outputs at t = %s s not computed at the states set: %s; the integrator may "
                   "retry a shorter step", t, err.text);
        else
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
    c->stop_defined = 0;
    c->stop_time = 0.0;
}
