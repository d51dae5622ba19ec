/* params.py: the cross-field rules of the designs (each field's own rule is in the generated
   variable table, from the same rule table as the Python dataclasses). */
#include "airsusp_model.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

void violations_add(airsusp_violations *v, const char *name, const char *value, const char *unit,
                    const char *rule) {
    if (v->n >= AIRSUSP_MAX_VIOLATIONS) return;
    airsusp_violation_text(v->text[v->n], AIRSUSP_TEXT, name, value, unit, rule);
    v->n++;
}

static void gas_checks(airsusp_design design, const airsusp_params *p, airsusp_violations *out) {
    double T0 = design == AIRSUSP_BPR ? p->T_D0 : p->T_0;
    if (p->linearized && p->resistance == AIRSUSP_RESISTANCE_ORIFICE)
        violations_add(out, "linearized", "True", "1",
                       "linearized = true needs resistance 1 or 2: the ISO 6358 orifice (3) has no linearization "
                       "at zero pressure difference (infinite slope)");
    if (p->linearized && p->thermal && !(p->T_w == 0.0 || p->T_w == T0)) {
        char num[64], t0[64], rule[AIRSUSP_TEXT];
        airsusp_format_number(p->T_w, num, sizeof num);
        airsusp_repr(T0, t0, sizeof t0);
        snprintf(rule, sizeof rule, "T_w = 0 or T_w = %s K (the static temperature) with linearized = true and "
                 "thermal = true: the linearized model is about the static equilibrium, which a wall at another "
                 "temperature does not keep", t0);
        violations_add(out, "T_w", num, "K", rule);
    }
}

/* the chamber volume V0 - A h must stay >= 0 over the whole travel */
static void travel(const char *name_h, double h, double A, double V0, const char *name_V, const char *name_A,
                   airsusp_violations *out) {
    char num[64], rule[AIRSUSP_TEXT];
    if (A * h > V0 * (1.0 + 1e-9)) {
        airsusp_format_number(h, num, sizeof num);
        snprintf(rule, sizeof rule, "%s*%s <= %s (the chamber must keep a non-negative volume over the "
                 "semi-stroke: %s <= %.6g m)", name_A, name_h, name_V, name_h, V0 / A);
        violations_add(out, name_h, num, "m", rule);
    }
}

/* "M = 500.0 kg, zeta = 0.35": the parameters refs with their values and units, appended to buf (derived.given) */
static void append_given(char *buf, size_t size, const airsusp_param_ref *refs, int n, const airsusp_params *p) {
    int i;
    for (i = 0; i < n; i++) {
        char num[64];
        const char *unit = refs[i].unit;
        int with_unit = unit[0] && strcmp(unit, "1") != 0;
        size_t used = strlen(buf);
        airsusp_format_number(*(const double *)((const char *)p + refs[i].offset), num, sizeof num);
        snprintf(buf + used, size - used, "%s%s = %s%s%s", i ? ", " : "", refs[i].name, num, with_unit ? " " : "",
                 with_unit ? unit : "");
    }
}

static int listed(const char *name, const char *const *names, int n) {
    int i;
    for (i = 0; i < n; i++)
        if (strcmp(name, names[i]) == 0) return 1;
    return 0;
}

/* derived.set_violation: those of the coefficients co of set that break the rule, following from the set's
   parameters and then from what more names */
static void set_violation(const airsusp_derived_set *set, const airsusp_coefficients *co, const char *more,
                          const airsusp_params *p, airsusp_violations *out) {
    static const char *const unchecked[] = AIRSUSP_UNCHECKED_TERMS, *const damping[] = AIRSUSP_DAMPING_TERMS;
    char bad[AIRSUSP_TEXT] = "'(", num[64], rule[AIRSUSP_TEXT];
    size_t used = 2;
    int i, any = 0;
    for (i = 0; i < co->n; i++) {
        double v = co->value[i];
        if (listed(co->name[i], unchecked, AIRSUSP_N_UNCHECKED_TERMS) || AIRSUSP_RULE_DERIVED_HOLDS(v)) continue;
        if (v == 0.0 && listed(co->name[i], damping, AIRSUSP_N_DAMPING_TERMS)) continue;
        airsusp_repr(v, num, sizeof num);
        snprintf(bad + used, sizeof bad - used, "%s%s = %s", any ? ", " : "", co->name[i], num);
        used = strlen(bad);
        any = 1;
    }
    if (!any) return;
    snprintf(bad + used, sizeof bad - used, ")'");
    snprintf(rule, sizeof rule, "%s for %s; they follow from ", AIRSUSP_RULE_DERIVED_TEXT, set->what);
    append_given(rule, sizeof rule, set->inputs, set->n, p);
    used = strlen(rule);
    snprintf(rule + used, sizeof rule - used, "%s, %s", more, AIRSUSP_DERIVED_BEYOND);
    violations_add(out, set->label, bad, "", rule);
}

/* derived.pneumatic_violations: a laminar pipe's or an orifice's resistance at the static state is held to R's own
   rule, as R is; then the Table 1 coefficients with it, naming the parameters of the law the design uses */
static void pneumatic_violations(airsusp_design design, const airsusp_params *p, airsusp_violations *out) {
    static const airsusp_derived_set laws[] = AIRSUSP_RESISTANCE_INPUTS, bpr = AIRSUSP_DERIVED_BPR,
                                     fav = AIRSUSP_DERIVED_FAV;
    const airsusp_derived_set *law = &laws[p->resistance - 1];
    airsusp_resistance r = resistance_law(p);
    airsusp_coefficients co;
    char given[256] = ", ", num[64]; /* three parameters and an R: under 200 characters */
    double R = design == AIRSUSP_BPR ? resistance_static_R(&r, p->P_D0, p->T_D0, p->R_g)
                                     : resistance_static_R(&r, p->P_0, p->T_0, p->R_g);
    append_given(given, sizeof given, law->inputs, law->n, p);
    if (p->resistance != AIRSUSP_RESISTANCE_LINEAR) {
        size_t used = strlen(given);
        airsusp_format_number(R, num, sizeof num);
        if (!AIRSUSP_RULE_OF_R_HOLDS(R)) {
            char rule[AIRSUSP_TEXT];
            snprintf(rule, sizeof rule, "%s (as R); it follows from %s at the static state, %s", AIRSUSP_RULE_OF_R_TEXT,
                     given + 2, AIRSUSP_DERIVED_BEYOND);
            violations_add(out, law->label, num, AIRSUSP_R_UNIT, rule);
            return;
        }
        snprintf(given + used, sizeof given - used, " (%s = %s %s)", law->label, num, AIRSUSP_R_UNIT);
    }
    if (design == AIRSUSP_BPR) bpr_coefficients(p, R, &co);
    else fav_coefficients(p, R, &co);
    set_violation(design == AIRSUSP_BPR ? &bpr : &fav, &co, given, p, out);
}

/* derived.passive_violations: the passive suspension's k and c (Eq. 34) */
static void passive_violations(const airsusp_params *p, airsusp_violations *out) {
    static const airsusp_derived_set set = AIRSUSP_DERIVED_PASSIVE;
    airsusp_coefficients co;
    co.n = 2;
    co.name[0] = "k";
    co.name[1] = "c";
    passive_coefficients(p, &co.value[0], &co.value[1]);
    set_violation(&set, &co, "", p, out);
}

/* derived.tyre_violations, for a two-mass design: the only designs with m_u > 0 (its own rule holds when these rules
   run); the FMI layer zeroes the parameters a design lacks, so a one-mass design's m_u is 0 (params.py asks
   isinstance(p, _TwoMass)) */
static void tyre_violations(const airsusp_params *p, airsusp_violations *out) {
    static const airsusp_derived_set set = AIRSUSP_DERIVED_TYRE;
    airsusp_coefficients co;
    if (!(p->m_u > 0.0)) return;
    tyre_terms(p, &co);
    set_violation(&set, &co, "", p, out);
}

/* _stop_checks: with end stops on, they engage before every cylinder's end */
static void stop_checks(airsusp_design design, const airsusp_params *p, airsusp_violations *out) {
    const char *name = "h_S";
    double h = p->h_S;
    char num[64], hs[64], rule[AIRSUSP_TEXT];
    if (!p->end_stops) return;
    if (design == AIRSUSP_BPR && p->h_D < h) {
        name = "h_D";
        h = p->h_D;
    }
    if (p->stop_clearance < h) return;
    airsusp_format_number(p->stop_clearance, num, sizeof num);
    airsusp_repr(h, hs, sizeof hs);
    snprintf(rule, sizeof rule, "stop_clearance < %s = %s m with end_stops = true (a stop engages before the "
             "cylinder's end)", name, hs);
    violations_add(out, "stop_clearance", num, "m", rule);
}

void params_cross_checks(airsusp_design design, const airsusp_params *p, airsusp_violations *out) {
    int before = out->n;
    if (design == AIRSUSP_BODY) return;
    if (design == AIRSUSP_PASSIVE) {
        stop_checks(design, p, out);
    } else {
        gas_checks(design, p, out);
        travel("h_S", p->h_S, p->A_S, p->V_S0, "V_S0", "A_S", out);
        if (design == AIRSUSP_BPR) travel("h_D", p->h_D, p->A_D, p->V_D0, "V_D0", "A_D", out);
        stop_checks(design, p, out);
    }
    if (out->n > before) return; /* the derived coefficients follow from fields the other rules have passed */
    if (design == AIRSUSP_PASSIVE) passive_violations(p, out);
    else pneumatic_violations(design, p, out);
    tyre_violations(p, out);
}

/* (P - P_atm) A_S = M g within 1e-6: the static equilibrium the outputs are measured from */
void levelling_violations(airsusp_design design, const airsusp_params *p, airsusp_violations *out) {
    const char *name = design == AIRSUSP_BPR ? "P_S0" : "P_0";
    double P = design == AIRSUSP_BPR ? p->P_S0 : p->P_0, F0, W;
    char num[64], M[64], A[64], level[64], rule[AIRSUSP_TEXT];
    if (design == AIRSUSP_PASSIVE) return;
    F0 = (P - p->P_atm) * p->A_S;
    W = p->M * p->g;
    if (fabs(F0 - W) > 1e-6 * W) {
        airsusp_format_number(P, num, sizeof num);
        airsusp_repr(p->M, M, sizeof M);
        airsusp_repr(p->A_S, A, sizeof A);
        airsusp_repr(p->P_atm + W / p->A_S, level, sizeof level);
        snprintf(rule, sizeof rule, "(P - P_atm)*A_S = M*g (levelled static equilibrium); with M = %s kg, "
                 "A_S = %s m2 that is %s = %s Pa", M, A, name, level);
        violations_add(out, name, num, "Pa", rule);
    }
}
