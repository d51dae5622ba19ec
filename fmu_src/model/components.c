/* components.py: Section 3.1 components. A chamber's volume is V = V0 + sigma A x for a strut
   extension x [m]; a resistance's flow is positive from its first port to its second [kg/s]. */
#include "airsusp_model.h"

#include <math.h>

#define PI 3.141592653589793

/* --- kinematics */
double chamber_volume(const airsusp_chamber *ch, double x) { return ch->V0 + ch->sigma * ch->A * x; }

/* --- Eq. 2, nonlinear: T0 (P/P0)^((gamma-1)/gamma) */
double chamber_temperature(const airsusp_chamber *ch, double P, double gamma) {
    return ch->T0 * pow(P / ch->P0, (gamma - 1.0) / gamma);
}

double chamber_pressure_rate(const airsusp_chamber *ch, double P, double x, double dx, double G_in, double gamma,
                             double R_g) {
    double V = chamber_volume(ch, x);
    return (-gamma * ch->sigma * ch->A * P * dx + gamma * R_g * chamber_temperature(ch, P, gamma) * G_in) / V;
}

/* Eq. 2 keeps the gas on the isentrope through (P0, T0): with the gas mass m as state,
   P = P0 (m / (rho0 V))^gamma, and a jump of x is an exact adiabatic compression. */
double chamber_density0(const airsusp_chamber *ch, double R_g) { return ch->P0 / (R_g * ch->T0); }

double chamber_mass0(const airsusp_chamber *ch, double R_g) { return chamber_density0(ch, R_g) * ch->V0; }

double chamber_pressure(const airsusp_chamber *ch, double m, double x, double gamma, double R_g) {
    return chamber_isentrope(ch, m, chamber_volume(ch, x), gamma, R_g, NULL);
}

/* P [Pa] of gas mass m in volume V on the isentrope, and its temperature into *T unless T is NULL: with
   the density ratio r = m / (rho0 V), P = P0 r^gamma and T = T0 r^(gamma - 1) = T0 r^gamma / r, one pow for
   both (the nonlinear models' right-hand side spends most of its time in pow) */
double chamber_isentrope(const airsusp_chamber *ch, double m, double V, double gamma, double R_g, double *T) {
    double r = m / (chamber_density0(ch, R_g) * V), s = pow(r, gamma);
    if (T) *T = ch->T0 * s / r;
    return ch->P0 * s;
}

/* --- Eq. 4, linear: dp/dt = -k_x dx + k_G G_in with p = P - P0 */
double chamber_linear_stiffness(const airsusp_chamber *ch, double gamma) {
    return gamma * ch->P0 * ch->sigma * ch->A / ch->V0;
}

double chamber_linear_capacity(const airsusp_chamber *ch, double gamma, double R_g) {
    return gamma * R_g * ch->T0 / ch->V0;
}

/* --- Eq. 5-6, piston equilibrium: sigma A (P - P_atm) */
double chamber_force(const airsusp_chamber *ch, double P, double P_atm) { return ch->sigma * ch->A * (P - P_atm); }

/* d/dt of chamber_force [N/s] at the pressure rate dP [Pa/s] */
double chamber_force_rate(const airsusp_chamber *ch, double dP) { return ch->sigma * ch->A * dP; }

airsusp_chamber reservoir(const char *name, const char *label, double V0, double P0, double T0) {
    airsusp_chamber ch;
    ch.name = name;
    ch.label = label;
    ch.A = 0.0;
    ch.sigma = 0;
    ch.V0 = V0;
    ch.P0 = P0;
    ch.T0 = T0;
    ch.h = HUGE_VAL;
    ch.h_name = "h";
    ch.t_name = "T";
    ch.A_w = 0.0;
    return ch;
}

/* the wall-area rule (THERMAL.md, params.py wall_areas): a cylinder of radius r = sqrt(A/pi) and length
   l = V0/A has A_w = 2 A + 2 pi r l; a reservoir as tall as its diameter, r = (V0/(2 pi))^(1/3), 6 pi r^2 */
double cylinder_wall_area(double A, double V0) {
    double r = sqrt(A / PI), l = V0 / A;
    return 2.0 * A + 2.0 * PI * r * l;
}

double reservoir_wall_area(double V0) {
    double r = pow(V0 / (2.0 * PI), 1.0 / 3.0);
    return 6.0 * PI * r * r;
}

/* ------------------------------------------------------------------ resistances */
/* Eq. 9: G = (P_1 - P_2) / R */
double linear_resistance_flow(const airsusp_resistance *r, double P1, double P2) { return (P1 - P2) / r->R; }

/* Eq. 8: G = rho_U pi D^4 / (128 mu L) (P_U - P_D), the upstream side at the higher pressure */
double laminar_pipe_k(const airsusp_resistance *r) { return PI * pow(r->D, 4.0) / (128.0 * r->mu * r->L); }

double laminar_pipe_flow(const airsusp_resistance *r, double P1, double T1, double P2, double T2, double R_g) {
    double rho_u = P1 >= P2 ? P1 / (R_g * T1) : P2 / (R_g * T2);
    return rho_u * laminar_pipe_k(r) * (P1 - P2);
}

double laminar_pipe_reynolds(const airsusp_resistance *r, double G) { return 4.0 * fabs(G) / (PI * r->D * r->mu); }

/* mu(T) = mu (T/T0)^(3/2) (T0 + S)/(T + S), S = 110.4 K for air (White, Viscous Fluid Flow) */
double sutherland_viscosity(double mu, double T0, double T) {
    return mu * pow(T / T0, 1.5) * (T0 + AIRSUSP_SUTHERLAND_S_AIR) / (T + AIRSUSP_SUTHERLAND_S_AIR);
}

/* Eq. 7, ISO 6358: choked for P_D/P_U <= b, subsonic above; above the laminar flow pressure ratio
   b_lam linear in the pressure difference (continued from the subsonic flow at b_lam to zero), where
   the ISO law's slope would be infinite. As physics/components.py: Orifice._one_way. */
double orifice_one_way(const airsusp_resistance *r, double Pu, double Tu, double Pd) {
    double choked = r->C * Pu * AIRSUSP_RHO_ANR * sqrt(AIRSUSP_T_ANR / Tu);
    double ratio = Pd / Pu, g_edge;
    if (ratio <= r->b) return choked;
    if (ratio <= r->b_lam) return choked * sqrt(1.0 - pow((ratio - r->b) / (1.0 - r->b), 2.0));
    g_edge = choked * sqrt(1.0 - pow((r->b_lam - r->b) / (1.0 - r->b), 2.0));
    return g_edge * (1.0 - ratio) / (1.0 - r->b_lam);
}

double orifice_flow(const airsusp_resistance *r, double P1, double T1, double P2, double T2) {
    if (P1 >= P2) return orifice_one_way(r, P1, T1, P2);
    return -orifice_one_way(r, P2, T2, P1);
}

double resistance_flow(const airsusp_resistance *r, double P1, double T1, double P2, double T2, double R_g) {
    switch (r->law) {
    case AIRSUSP_RESISTANCE_LAMINAR: return laminar_pipe_flow(r, P1, T1, P2, T2, R_g);
    case AIRSUSP_RESISTANCE_ORIFICE: return orifice_flow(r, P1, T1, P2, T2);
    default: return linear_resistance_flow(r, P1, P2);
    }
}

double resistance_linear_R(const airsusp_resistance *r, double P0, double T0, double R_g) {
    if (r->law == AIRSUSP_RESISTANCE_LAMINAR) return R_g * T0 / (P0 * laminar_pipe_k(r));
    return r->R; /* the orifice has none: the parameter rules refuse a linearized orifice */
}

/* the orifice's: the inverse slope of its laminar region's flow, (1 - b_lam) / (C rho_ANR sqrt(T_ANR / T0)
   sqrt(1 - ((b_lam - b) / (1 - b))^2)), as Orifice.static_R */
double resistance_static_R(const airsusp_resistance *r, double P0, double T0, double R_g) {
    double edge;
    if (r->law != AIRSUSP_RESISTANCE_ORIFICE) return resistance_linear_R(r, P0, T0, R_g);
    edge = sqrt(1.0 - pow((r->b_lam - r->b) / (1.0 - r->b), 2.0));
    return (1.0 - r->b_lam) / (r->C * AIRSUSP_RHO_ANR * sqrt(AIRSUSP_T_ANR / T0) * edge);
}

/* ------------------------------------------------------------------ beyond the paper: tyre, end stops */
double tyre_static_deflection(const airsusp_tyre *t) { return t->static_load / t->k_t; }

double tyre_penetration(const airsusp_tyre *t, double u, double z_u) { return tyre_static_deflection(t) + u - z_u; }

double tyre_contact_law(const airsusp_tyre *t, double u, double du, double z_u, double v_u) {
    return t->k_t * tyre_penetration(t, u, z_u) + t->c_t * (du - v_u);
}

double tyre_dynamic_law(const airsusp_tyre *t, double u, double du, double z_u, double v_u) {
    return t->k_t * (u - z_u) + t->c_t * (du - v_u);
}

/* min(delta, law / k_t): > 0 exactly in contact, continuous in the state */
double tyre_contact_margin(const airsusp_tyre *t, double u, double du, double z_u, double v_u) {
    double d = tyre_penetration(t, u, z_u), l = tyre_contact_law(t, u, du, z_u, v_u) / t->k_t;
    return d < l ? d : l;
}

double tyre_force(const airsusp_tyre *t, double u, double du, double z_u, double v_u) {
    if (tyre_contact_margin(t, u, du, z_u, v_u) > 0.0) return tyre_contact_law(t, u, du, z_u, v_u);
    return 0.0;
}

int end_stop_side(const airsusp_end_stop *s, double x) {
    if (x > s->clearance) return 1;
    if (x < -s->clearance) return -1;
    return 0;
}

double end_stop_deflection(const airsusp_end_stop *s, double x) {
    double d = fabs(x) - s->clearance;
    return d > 0.0 ? d : 0.0;
}

/* the force along the extension of the stop on side (+1, -1), continued past its engagement */
double end_stop_force_on(const airsusp_end_stop *s, int side, double x, double dx) {
    double d = side * x - s->clearance, f = s->k * d + s->k3 * pow(d, 3.0) + s->c * (side * dx);
    return -side * (f > 0.0 ? f : 0.0);
}

double end_stop_force(const airsusp_end_stop *s, double x, double dx) {
    int side = end_stop_side(s, x);
    return side ? end_stop_force_on(s, side, x, dx) : 0.0;
}

/* d/dt of end_stop_force [N/s] along the ramp x + dx t (dx held): -(k + 3 k3 d^2) dx while the buffer
   pushes, 0 while free or clamped (the damping c dx is constant along the ramp) */
double end_stop_force_rate(const airsusp_end_stop *s, double x, double dx) {
    int side = end_stop_side(s, x);
    double d;
    if (!side || end_stop_force_on(s, side, x, dx) == 0.0) return 0.0;
    d = side * x - s->clearance;
    return -(s->k + 3.0 * s->k3 * d * d) * dx;
}

double end_stop_stored_energy(const airsusp_end_stop *s, double x) {
    double d = end_stop_deflection(s, x);
    return 0.5 * s->k * d * d + 0.25 * s->k3 * pow(d, 4.0);
}
