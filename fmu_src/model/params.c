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

double params_R_linear(airsusp_design design, const airsusp_params *p) {
    if (p->resistance == AIRSUSP_RESISTANCE_LAMINAR) {
        airsusp_resistance r = resistance_law(p);
        return design == AIRSUSP_BPR ? resistance_linear_R(&r, p->P_D0, p->T_D0, p->R_g)
                                     : resistance_linear_R(&r, p->P_0, p->T_0, p->R_g);
    }
    return p->R;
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

/* the rule of the Table 1 coefficients, naming the parameters they follow from with their values and units
   (params.py: _derived_checks) */
static void table1_rule(airsusp_design design, const airsusp_params *p, char *rule, size_t size) {
    static const airsusp_param_ref bpr[] = AIRSUSP_BPR_TABLE1_INPUTS, fav[] = AIRSUSP_FAV_TABLE1_INPUTS;
    const airsusp_param_ref *refs = design == AIRSUSP_BPR ? bpr : fav;
    int i, n = design == AIRSUSP_BPR ? AIRSUSP_N_BPR_TABLE1_INPUTS : AIRSUSP_N_FAV_TABLE1_INPUTS;
    size_t used;
    snprintf(rule, size, "finite and > 0 (stiffnesses, corner frequencies, omega_n, psi, lambda); they follow from ");
    for (i = 0; i < n; i++) {
        char num[64];
        const char *unit = refs[i].unit;
        airsusp_format_number(*(const double *)((const char *)p + refs[i].offset), num, sizeof num);
        used = strlen(rule);
        snprintf(rule + used, size - used, "%s%s = %s%s%s", i ? ", " : "", refs[i].name, num,
                 (unit[0] && strcmp(unit, "1") != 0) ? " " : "", (unit[0] && strcmp(unit, "1") != 0) ? unit : "");
    }
    used = strlen(rule);
    snprintf(rule + used, size - used, ", values beyond any physical range together");
}

/* the Table 1 coefficients of the design are finite and > 0 (no overflow, no underflow) */
static void derived_checks(airsusp_design design, const airsusp_params *p, airsusp_violations *out) {
    airsusp_coefficients co;
    char bad[AIRSUSP_TEXT] = "(", num[64];
    size_t used = 1;
    int i, any = 0;
    if (design == AIRSUSP_BPR) bpr_coefficients(p, &co);
    else fav_coefficients(p, &co);
    for (i = 0; i < co.n; i++) {
        double v = co.value[i];
        if (strcmp(co.name[i], "F0") == 0 || (isfinite(v) && v > 0.0)) continue;
        airsusp_repr(v, num, sizeof num);
        used += (size_t)snprintf(bad + used, used < sizeof bad ? sizeof bad - used : 0, "%s%s = %s",
                                 any ? ", " : "", co.name[i], num);
        if (used >= sizeof bad) used = sizeof bad - 1;
        any = 1;
    }
    if (!any) return;
    snprintf(bad + used, sizeof bad - used, ")");
    {
        char quoted[AIRSUSP_TEXT + 2], rule[AIRSUSP_TEXT];
        snprintf(quoted, sizeof quoted, "'%s'", bad);
        table1_rule(design, p, rule, sizeof rule);
        violations_add(out, "Table 1 coefficients", quoted, "", rule);
    }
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
        return;
    }
    gas_checks(design, p, out);
    travel("h_S", p->h_S, p->A_S, p->V_S0, "V_S0", "A_S", out);
    if (design == AIRSUSP_BPR) travel("h_D", p->h_D, p->A_D, p->V_D0, "V_D0", "A_D", out);
    stop_checks(design, p, out);
    if (out->n == before) derived_checks(design, p, out);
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
