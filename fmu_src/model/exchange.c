/* Model Exchange: an assembly as the equations a host's integrator solves (airsusp_model.h, exchange.c).
   The same right-hand sides as the communication step's integrators (assemblies.c): the probed
   matrix of a linearized model, the adaptive integrator's nonlinear right-hand side, or the smooth
   dynamics of the current mode of a piecewise model (end stops, tyre lift-off), the mode being held
   between events and changed only by airsusp_update_mode, so the host's integrator sees smooth
   equations and locates each mode change from the event indicators. The dissipated work E_diss, the
   communication step's quadrature, is the last continuous state: the host integrates its power. */
#include "airsusp_model.h"

#include <math.h>
#include <string.h>

/* where the chambers' states begin in an assembly's state vector */
static int chamber_offset(const airsusp_assembly *a) {
    switch (a->kind) {
    case AIRSUSP_QUARTER_CAR: return 2;
    case AIRSUSP_QUARTER_CAR2: return 4;
    case AIRSUSP_STRUT: return 0;
    default: return a->n; /* no chambers */
    }
}

int airsusp_n_states(const airsusp_assembly *a) {
    /* the sprung body's last state is the time of its road: the host's time, not a state of its own; a
       pneumatic assembly's last is E_diss [J], the communication step's quadrature, here a continuous state
       whose derivative is the power dissipated at the resistance (a host integrates it with the others) */
    return a->kind == AIRSUSP_SPRUNG_BODY ? a->n - 1 : a->n + a->pneumatic;
}

void airsusp_get_states(const airsusp_assembly *a, double *x) {
    memcpy(x, a->y, sizeof(double) * (size_t)airsusp_n_states(a));
}

void airsusp_set_states(airsusp_assembly *a, const double *x) {
    memcpy(a->y, x, sizeof(double) * (size_t)airsusp_n_states(a));
}

/* The scales of the communication step's error control (its absolute tolerance over its relative one,
   assemblies.c): a host integrator that takes rtol * nominal as its absolute tolerance controls the
   error as the step does. Positions 1 mm, velocities 0.1 m/s, a linearized q 1 kPa; a gas mass its
   static mass (its error is relative). E_diss, which the step keeps outside its error control, has the
   work of the static load over the position's 1 mm (4.9 J for the 500 kg car): smaller nominals make the
   host's step control chase E_diss near 0 for nothing (fmpy's CVode at rtol 1e-10 over 0.5 s of a 1.5 Hz
   road: 2 to 11 % more right-hand sides at 1e-3 J, the same E_diss), larger ones leave it to the others
   (the nonlinear BPRStrut: 16 % fewer right-hand sides, E_diss 9x less accurate against co-simulation). */
void airsusp_nominals(const airsusp_assembly *a, double *nominal) {
    double m0[AIRSUSP_MAX_CHAMBERS];
    int i, first = chamber_offset(a), n = a->kind == AIRSUSP_SPRUNG_BODY ? airsusp_n_states(a) : a->n;
    for (i = 0; i < first && i < n; i++) nominal[i] = i % 2 == 0 ? 1e-3 : 0.1;
    if (first >= n) return;
    if (!a->linearized) network_static_masses(&a->net, m0);
    for (i = first; i < n; i++) nominal[i] = a->linearized ? 1e3 : m0[(i - first) % a->net.n_chambers];
    if (a->pneumatic) nominal[n] = network_static_force(&a->net) * 1e-3;
}

/* the derivatives of a model stepped by expm: the probed matrix's rows of the states, on [x, w, dw] */
static void linear_derivatives(const airsusp_assembly *a, double w, double dw, double *dxdt) {
    double s[AIRSUSP_MAX_DIM];
    memcpy(s, a->y, sizeof(double) * (size_t)a->n);
    s[a->n] = w;
    s[a->n + 1] = dw;
    matvec(a->n, a->n + 2, &a->stepper.A[0][0], AIRSUSP_MAX_DIM, s, dxdt);
}

/* the stroke [m] of a linear system's state s = [x..., w, dw] (the assembly's layout: inputs after a->n) */
static double linear_stroke(const airsusp_assembly *a, const double *s) {
    return a->kind == AIRSUSP_STRUT ? s[a->n] : a->kind == AIRSUSP_QUARTER_CAR2 ? s[0] - s[2] : s[0] - s[a->n];
}

/* (P_a - P_b) of the linearized model's link at s = [x..., w, dw]: the dissipated power is gap^2 / (R rho0) */
static double linear_gap_of(const airsusp_assembly *a, const double *s) {
    return network_linear_gap(&a->net, s + a->nb, linear_stroke(a, s));
}

airsusp_code airsusp_derivatives(const airsusp_assembly *a, double w, double dw, double *dxdt, airsusp_error *err) {
    /* the assembly's rates end with dE_diss/dt, the dissipated power [W] (the last continuous state's rate);
       they go to a buffer of the whole assembly state, and only the continuous states' reach dxdt, the
       host's array of n (a nonlinear strut had written one double past a host's array: a heap corruption
       seen at free) */
    double all[AIRSUSP_MAX_DIM];
    airsusp_code rc = AIRSUSP_OK;
    int i, n = airsusp_n_states(a);
    if (a->kind == AIRSUSP_SPRUNG_BODY) { /* M z'' = F - M g */
        all[0] = a->y[1];
        all[1] = w / a->M - a->g;
    } else if (a->piecewise) {
        rc = assembly_rhs_mode(a, a->y, w, dw, a->mode, 1.0, all, err);
    } else if (a->linearized) {
        linear_derivatives(a, w, dw, all);
        if (a->pneumatic) { /* the probed matrix has no row of the quadratic dE_diss/dt */
            double s[AIRSUSP_MAX_DIM], gap;
            memcpy(s, a->y, sizeof(double) * (size_t)a->n);
            s[a->n] = w;
            s[a->n + 1] = dw;
            gap = linear_gap_of(a, s);
            all[a->n] = gap * gap * network_linear_dissipation_scale(&a->net);
        }
    } else {
        rc = assembly_rhs(a, a->y, w, dw, all, err);
    }
    if (rc != AIRSUSP_OK) return rc;
    for (i = 0; i < n; i++) {
        if (!isfinite(all[i]))
            return airsusp_fail(err, AIRSUSP_INTEGRATION_ERROR, "the derivative of state %d is not finite (%g)", i,
                                all[i]);
        dxdt[i] = all[i];
    }
    return AIRSUSP_OK;
}

int airsusp_n_event_indicators(const airsusp_assembly *a) {
    switch (a->kind) {
    case AIRSUSP_QUARTER_CAR:
    case AIRSUSP_PASSIVE_QUARTER_CAR: return 2;  /* the two stops */
    case AIRSUSP_QUARTER_CAR2: return 3;         /* the two stops and the tyre */
    default: return 0; /* a strut's stop force follows its input x, a body has no contact */
    }
}

/* the suspension's stroke [m] and its rate [m/s] at state y for road u, du */
static void stroke_of(const airsusp_assembly *a, const double *y, double u, double du, double *x, double *dx) {
    *x = a->kind == AIRSUSP_QUARTER_CAR2 ? y[0] - y[2] : y[0] - u;
    *dx = a->kind == AIRSUSP_QUARTER_CAR2 ? y[1] - y[3] : y[1] - du;
}

void airsusp_event_indicators(const airsusp_assembly *a, double w, double dw, double *z) {
    double x, dx;
    if (airsusp_n_event_indicators(a) == 0) return;
    stroke_of(a, a->y, w, dw, &x, &dx);
    /* > 0 exactly where end_stop_side and tyre_contact_margin (assembly_mode) say the contact is on */
    z[0] = a->has_stop ? x - a->stop.clearance : 1.0;
    z[1] = a->has_stop ? -x - a->stop.clearance : 1.0;
    if (a->kind == AIRSUSP_QUARTER_CAR2) z[2] = tyre_contact_margin(&a->tyre, w, dw, a->y[2], a->y[3]);
}

int airsusp_update_mode(airsusp_assembly *a, double w, double dw) {
    double z[AIRSUSP_MAX_EVENT_INDICATORS];
    int mode, contact, side, old_side = AIRSUSP_MODE_SIDE(a->mode);
    if (!a->piecewise) return 0;
    mode = assembly_mode(a, a->y, w, dw);
    contact = AIRSUSP_MODE_CONTACT(mode);
    side = AIRSUSP_MODE_SIDE(mode);
    /* A host's root finder stops where an indicator changed sign or where it is exactly 0 (seen: a
       landing wheel at zero penetration). At 0 the contact it bounds is neither on nor off by the
       state's sign, so it changes: the crossing the host located. */
    airsusp_event_indicators(a, w, dw, z);
    if (a->kind == AIRSUSP_QUARTER_CAR2 && z[2] == 0.0) contact = !AIRSUSP_MODE_CONTACT(a->mode);
    if (a->has_stop && z[0] == 0.0) side = old_side == 1 ? 0 : 1;
    if (a->has_stop && z[1] == 0.0) side = old_side == -1 ? 0 : -1;
    mode = AIRSUSP_MODE(contact, side);
    if (mode == a->mode) return 0;
    a->mode = mode;
    return 1;
}

int airsusp_has_jacobian(const airsusp_assembly *a) { return a->kind != AIRSUSP_SPRUNG_BODY && a->linearized; }

typedef struct {
    const airsusp_assembly *a;
    int mode;
} mode_probe;

/* the linear part of a mode (its stop left out) on s = [x, w, dw, 1] */
static void mode_map(const void *ctx, const double *s, double *out) {
    const mode_probe *p = (const mode_probe *)ctx;
    int n = p->a->n, mode = p->mode - AIRSUSP_MODE_SIDE(p->mode); /* the same contact, no stop */
    airsusp_error err;
    assembly_rhs_mode(p->a, s, s[n], s[n + 1], mode, s[n + 2], out, &err);
    out[n] = out[n + 1] = out[n + 2] = 0.0;
}

/* the engaged stop's part: F = -side max(0, k d + k3 d^3 + c side dx), d = side x - clearance */
static void add_stop_jacobian(const airsusp_assembly *a, double w, double dw, double jac[][AIRSUSP_MAX_DIM]) {
    int side = AIRSUSP_MODE_SIDE(a->mode), n = a->n, two = a->kind == AIRSUSP_QUARTER_CAR2;
    double x, dx, d, f, Fx, Fdx;
    if (!side) return;
    stroke_of(a, a->y, w, dw, &x, &dx);
    d = side * x - a->stop.clearance;
    f = a->stop.k * d + a->stop.k3 * pow(d, 3.0) + a->stop.c * (side * dx);
    if (!(f > 0.0)) return;
    Fx = -(a->stop.k + 3.0 * a->stop.k3 * d * d); /* dF/dx, the same on either side */
    Fdx = -a->stop.c;
    jac[1][0] += Fx / a->M;
    jac[1][1] += Fdx / a->M;
    if (two) { /* x = z - z_u acts on the body and, reversed, on the wheel */
        jac[1][2] -= Fx / a->M;
        jac[1][3] -= Fdx / a->M;
        jac[3][0] -= Fx / a->m_u;
        jac[3][1] -= Fdx / a->m_u;
        jac[3][2] += Fx / a->m_u;
        jac[3][3] += Fdx / a->m_u;
    } else { /* x = z - u */
        jac[1][n] -= Fx / a->M;
        jac[1][n + 1] -= Fdx / a->M;
    }
}

/* the row of dE_diss/dt = scale gap(s)^2 in the assembly's layout s = [x..., w, dw]: 2 scale gap dgap/ds_j
   (gap is linear in s: each dgap/ds_j is the difference of two probes, exact) */
static void add_power_row(const airsusp_assembly *a, double w, double dw, double *row) {
    double s[AIRSUSP_MAX_DIM], e[AIRSUSP_MAX_DIM], g0, gap, scale = network_linear_dissipation_scale(&a->net);
    int j, n = a->n;
    memcpy(s, a->y, sizeof(double) * (size_t)n);
    s[n] = w;
    s[n + 1] = dw;
    gap = linear_gap_of(a, s);
    for (j = 0; j < n + 2; j++) e[j] = 0.0;
    g0 = linear_gap_of(a, e);
    for (j = 0; j < n + 2; j++) {
        e[j] = 1.0;
        row[j] = 2.0 * scale * gap * (linear_gap_of(a, e) - g0);
        e[j] = 0.0;
    }
}

airsusp_code airsusp_jacobian(const airsusp_assembly *a, double w, double dw, double jac[][AIRSUSP_MAX_DIM],
                              airsusp_error *err) {
    /* J on the assembly's layout [x..., w, dw] (x: a->n states, without E_diss), then moved to the host's
       layout [the continuous states (E_diss last, on which nothing depends), w, dw] */
    double J[AIRSUSP_MAX_STATES][AIRSUSP_MAX_DIM];
    int i, j, n = a->n, ns = airsusp_n_states(a);
    if (!airsusp_has_jacobian(a))
        return airsusp_fail(err, AIRSUSP_INPUT_ERROR, "the nonlinear model provides no state-space matrices");
    if (!a->piecewise) {
        for (i = 0; i < n; i++)
            for (j = 0; j < n + 2; j++) J[i][j] = a->stepper.A[i][j];
    } else {
        airsusp_matrix M;
        mode_probe p;
        p.a = a;
        p.mode = a->mode;
        linear_matrix(mode_map, &p, n + 3, M); /* exact: the mode's equations are linear in s */
        for (i = 0; i < n; i++)
            for (j = 0; j < n + 2; j++) J[i][j] = M[i][j];
        add_stop_jacobian(a, w, dw, J);
    }
    if (a->pneumatic) add_power_row(a, w, dw, J[n]);
    for (i = 0; i < ns; i++) {
        for (j = 0; j < n; j++) jac[i][j] = J[i][j];
        for (j = n; j < ns; j++) jac[i][j] = 0.0; /* by E_diss */
        jac[i][ns] = J[i][n];
        jac[i][ns + 1] = J[i][n + 1];
    }
    return AIRSUSP_OK;
}
