/* architectures.py: chambers joined by resistances, all moved by one strut extension x [m].
   BPR (Section 3.2): spring S (isolated), damper chambers DA (+) and DB (-), by-pass DA -> DB.
   FAV (Section 3.3): spring S and reservoir A, one resistance S -> A. */
#include "airsusp_model.h"

#include <math.h>
#include <stdio.h>

airsusp_resistance resistance_law(const airsusp_params *p) {
    airsusp_resistance r;
    r.law = p->resistance;
    r.R = p->R;
    r.D = p->D;
    r.L = p->L;
    r.mu = p->mu;
    r.C = p->C;
    r.b = p->b;
    r.r_lin = 1e-4;
    return r;
}

static airsusp_chamber chamber(const char *name, const char *label, double A, int sigma, double V0, double P0,
                               double T0, double h, const char *h_name) {
    airsusp_chamber ch;
    ch.name = name;
    ch.label = label;
    ch.A = A;
    ch.sigma = sigma;
    ch.V0 = V0;
    ch.P0 = P0;
    ch.T0 = T0;
    ch.h = h;
    ch.h_name = h_name;
    return ch;
}

static void gas(const airsusp_params *p, airsusp_network *net) {
    net->gamma = p->gamma;
    net->R_g = p->R_g;
    net->P_atm = p->P_atm;
    net->n_links = 1;
    net->links[0].law = resistance_law(p);
}

/* BPR (Fig. 3): S isolated (its T0 never enters); DA grows and DB shrinks with the extension */
void bpr_network(const airsusp_params *p, airsusp_network *net) {
    net->n_chambers = 3;
    net->chambers[0] = chamber("P_S", "S", p->A_S, +1, p->V_S0, p->P_S0, p->T_D0, p->h_S, "h_S");
    net->chambers[1] = chamber("P_DA", "DA", p->A_D, +1, p->V_D0, p->P_D0, p->T_D0, p->h_D, "h_D");
    net->chambers[2] = chamber("P_DB", "DB", p->A_D, -1, p->V_D0, p->P_D0, p->T_D0, p->h_D, "h_D");
    gas(p, net);
    net->links[0].a = 1;
    net->links[0].b = 2;
}

/* FAV (Fig. 6): spring S joined to reservoir A through the resistance S -> A */
void fav_network(const airsusp_params *p, airsusp_network *net) {
    net->n_chambers = 2;
    net->chambers[0] = chamber("P_S", "S", p->A_S, +1, p->V_S0, p->P_0, p->T_0, p->h_S, "h_S");
    net->chambers[1] = reservoir("P_A", "A", p->V_A0, p->P_0, p->T_0);
    gas(p, net);
    net->links[0].a = 0;
    net->links[0].b = 1;
}

/* F0 [N]: the strut force at the static pressures (Eq. 5, 15) */
double network_static_force(const airsusp_network *net) {
    double s = 0.0;
    int i;
    for (i = 0; i < net->n_chambers; i++) s += chamber_force(&net->chambers[i], net->chambers[i].P0, net->P_atm);
    return s;
}

/* total strut force [N] on the body at absolute pressures P (Eq. 5, 14) */
double network_force(const airsusp_network *net, const double *P) {
    double s = 0.0;
    int i;
    for (i = 0; i < net->n_chambers; i++) s += chamber_force(&net->chambers[i], P[i], net->P_atm);
    return s;
}

/* d/dt of network_force [N/s] at the pressure rates dP [Pa/s] */
double network_force_rate(const airsusp_network *net, const double *dP) {
    double s = 0.0;
    int i;
    for (i = 0; i < net->n_chambers; i++) s += chamber_force_rate(&net->chambers[i], dP[i]);
    return s;
}

/* ---------------------------------------------------------------- nonlinear (Eq. 2 + law) */
void network_flows(const airsusp_network *net, const double *P, double *G) {
    int l;
    for (l = 0; l < net->n_links; l++) {
        const airsusp_link *ln = &net->links[l];
        const airsusp_chamber *ca = &net->chambers[ln->a], *cb = &net->chambers[ln->b];
        G[l] = resistance_flow(&ln->law, P[ln->a], chamber_temperature(ca, P[ln->a], net->gamma), P[ln->b],
                               chamber_temperature(cb, P[ln->b], net->gamma), net->R_g);
    }
}

airsusp_code network_pressures(const airsusp_network *net, const double *m, double x, double *P,
                               airsusp_error *err) {
    int i;
    for (i = 0; i < net->n_chambers; i++) {
        const airsusp_chamber *ch = &net->chambers[i];
        char rule[96];
        if (chamber_volume(ch, x) <= 0.0) {
            snprintf(rule, sizeof rule, "the volume of chamber %s stays > 0", ch->label);
            return airsusp_input_violation(err, "x", x, "m", rule);
        }
        if (!(m[i] > 0.0)) {
            char num[64];
            airsusp_repr(m[i], num, sizeof num);
            return airsusp_fail(err, AIRSUSP_INTEGRATION_ERROR, "gas mass of chamber %s = %s kg left the "
                                "physical range (> 0)", ch->label, num);
        }
        P[i] = chamber_pressure(ch, m[i], x, net->gamma, net->R_g);
    }
    return AIRSUSP_OK;
}

void network_static_masses(const airsusp_network *net, double *m) {
    int i;
    for (i = 0; i < net->n_chambers; i++) m[i] = chamber_mass0(&net->chambers[i], net->R_g);
}

/* dm/dt [kg/s] of every chamber: the net inflow through the links */
void network_mass_rates(const airsusp_network *net, const double *P, double *G_in) {
    double G[1];
    int i, l;
    for (i = 0; i < net->n_chambers; i++) G_in[i] = 0.0;
    network_flows(net, P, G);
    for (l = 0; l < net->n_links; l++) {
        G_in[net->links[l].a] -= G[l];
        G_in[net->links[l].b] += G[l];
    }
}

/* dP/dt [Pa/s] by Eq. 2 (the oracle the mass formulation is tested against) */
void network_pressure_rates(const airsusp_network *net, const double *P, double x, double dx, double *dP) {
    double G_in[AIRSUSP_MAX_CHAMBERS];
    int i;
    network_mass_rates(net, P, G_in);
    for (i = 0; i < net->n_chambers; i++)
        dP[i] = chamber_pressure_rate(&net->chambers[i], P[i], x, dx, G_in[i], net->gamma, net->R_g);
}

/* ---------------------------------------------------------------- linear (Eq. 4 + Eq. 9) */
void network_linear_R(const airsusp_network *net, double *R) {
    int l;
    for (l = 0; l < net->n_links; l++) {
        const airsusp_chamber *ca = &net->chambers[net->links[l].a];
        R[l] = resistance_linear_R(&net->links[l].law, ca->P0, ca->T0, net->R_g);
    }
}

/* With q_i = p_i + c_i x the extension rate drops out: dq_i/dt = w_i G_in_i, G = (p_a - p_b) / R */
void network_linear_q_rates(const airsusp_network *net, const double *q, double x, double *rate) {
    double p[AIRSUSP_MAX_CHAMBERS], R[1];
    int i, l;
    network_linear_R(net, R);
    for (i = 0; i < net->n_chambers; i++) {
        p[i] = q[i] - chamber_linear_stiffness(&net->chambers[i], net->gamma) * x;
        rate[i] = 0.0;
    }
    for (l = 0; l < net->n_links; l++) {
        int a = net->links[l].a, b = net->links[l].b;
        double G = (p[a] - p[b]) / R[l];
        rate[a] -= chamber_linear_capacity(&net->chambers[a], net->gamma, net->R_g) * G;
        rate[b] += chamber_linear_capacity(&net->chambers[b], net->gamma, net->R_g) * G;
    }
}

/* dP/dt [Pa/s] of the linear model (Eq. 4): dq_i/dt - c_i dx, from the state rates dq of network_linear_q_rates */
void network_linear_pressure_rates(const airsusp_network *net, const double *dq, double dx, double *dP) {
    int i;
    for (i = 0; i < net->n_chambers; i++) dP[i] = dq[i] - chamber_linear_stiffness(&net->chambers[i], net->gamma) * dx;
}

void network_linear_pressures(const airsusp_network *net, const double *q, double x, double *P) {
    int i;
    for (i = 0; i < net->n_chambers; i++)
        P[i] = net->chambers[i].P0 + q[i] - chamber_linear_stiffness(&net->chambers[i], net->gamma) * x;
}

void network_linear_flows(const airsusp_network *net, const double *P, double *G) {
    double R[1];
    int l;
    network_linear_R(net, R);
    for (l = 0; l < net->n_links; l++) G[l] = (P[net->links[l].a] - P[net->links[l].b]) / R[l];
}

/* the smallest semi-stroke [m] of the moving cylinders */
double network_stroke_limit(const airsusp_network *net) {
    double limit = HUGE_VAL;
    int i;
    for (i = 0; i < net->n_chambers; i++)
        if (net->chambers[i].sigma != 0 && net->chambers[i].h < limit) limit = net->chambers[i].h;
    return limit;
}

airsusp_code network_check_stroke(const airsusp_network *net, double x, const char *name, airsusp_error *err) {
    int i;
    if (fabs(x) <= network_stroke_limit(net)) return AIRSUSP_OK;
    for (i = 0; i < net->n_chambers; i++) {
        const airsusp_chamber *ch = &net->chambers[i];
        if (ch->sigma != 0 && !(fabs(x) <= ch->h)) {
            char rule[256], h[64];
            airsusp_repr(ch->h, h, sizeof h);
            snprintf(rule, sizeof rule, "|%s| <= %s = %s m, the semi-stroke of the cylinder of chamber %s", name,
                     ch->h_name, h, ch->label);
            return airsusp_input_violation(err, name, x, "m", rule);
        }
    }
    return AIRSUSP_OK;
}
