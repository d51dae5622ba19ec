/* table1.py: the linear coefficients of a design (Table 1; Eq. 12, 13, 16, 17, 21-24, 34), the tyre terms. */
#include "airsusp_model.h"

#include <math.h>

static void put(airsusp_coefficients *out, const char *name, double v) {
    out->name[out->n] = name;
    out->value[out->n++] = v;
}

void bpr_coefficients(const airsusp_params *p, double R, airsusp_coefficients *out) {
    double k_S = p->gamma * pow(p->A_S, 2.0) * p->P_S0 / p->V_S0;
    double k_D = 2.0 * p->gamma * pow(p->A_D, 2.0) * p->P_D0 / p->V_D0;
    double omega_D = 2.0 * p->gamma * p->R_g * p->T_D0 / (R * p->V_D0);
    double omega_SD = k_S / (k_S + k_D) * omega_D;
    double omega_n = sqrt(k_S / p->M);
    out->n = 0;
    put(out, "k_S", k_S);
    put(out, "k_D", k_D);
    put(out, "omega_D", omega_D);
    put(out, "beta_D", k_D / omega_D);
    put(out, "omega_SD", omega_SD);
    put(out, "omega_n", omega_n);
    put(out, "psi", omega_n / omega_D);
    put(out, "lambda", omega_D / omega_SD);
    put(out, "F0", (p->P_S0 - p->P_atm) * p->A_S);
    put(out, "k_low", k_S);
    put(out, "k_high", k_S + k_D);
    put(out, "omega_zero", omega_SD);
    put(out, "omega_pole", omega_D);
}

void fav_coefficients(const airsusp_params *p, double R, airsusp_coefficients *out) {
    double k_S = p->gamma * p->P_0 * pow(p->A_S, 2.0) / p->V_S0;
    double k_SA = p->gamma * p->P_0 * pow(p->A_S, 2.0) / (p->V_S0 + p->V_A0);
    double omega_A = p->gamma * p->R_g * p->T_0 / (R * p->V_A0);
    double omega_SA = omega_A * k_S / k_SA;
    double omega_n = sqrt(k_SA / p->M);
    out->n = 0;
    put(out, "k_S", k_S);
    put(out, "k_SA", k_SA);
    put(out, "omega_A", omega_A);
    put(out, "omega_SA", omega_SA);
    put(out, "omega_n", omega_n);
    put(out, "psi", omega_n / omega_SA);
    put(out, "lambda", omega_SA / omega_A);
    put(out, "F0", (p->P_0 - p->P_atm) * p->A_S);
    put(out, "k_low", k_SA);
    put(out, "k_high", k_S);
    put(out, "omega_zero", omega_A);
    put(out, "omega_pole", omega_SA);
}

/* Eq. 34: k = M omega_n^2 [N/m], c = 2 zeta omega_n M [N s/m] */
void passive_coefficients(const airsusp_params *p, double *k, double *c) {
    *k = p->M * pow(p->omega_n, 2.0);
    *c = 2.0 * p->zeta * p->omega_n * p->M;
}

/* F_t0 = (M + m_u) g [N], delta_t0 = F_t0 / k_t [m], k_t/m_u [1/s2], c_t/m_u [1/s] */
void tyre_terms(const airsusp_params *p, airsusp_coefficients *out) {
    double F_t0 = (p->M + p->m_u) * p->g;
    out->n = 0;
    put(out, "F_t0", F_t0);
    put(out, "delta_t0", F_t0 / p->k_t);
    put(out, "k_t/m_u", p->k_t / p->m_u);
    put(out, "c_t/m_u", p->c_t / p->m_u);
}
