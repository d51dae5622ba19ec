/* body.py: the sprung body of a toolchain coupling, a mass M under gravity g pushed up by the total
   strut force F, over a cosine bump road it carries. M z'' = F - M g (z from static equilibrium);
   over a step the force is the ramp F + dF tau and the step is the closed form of that motion.
   State: z [m], v [m/s] and the time t [s] (the road is a function of it). */
#include "airsusp_model.h"

#include <math.h>
#include <string.h>

#define PI 3.141592653589793

/* generated, airsusp_physics.h */
static const char *const BODY_OUTPUTS[] = AIRSUSP_BODY_OUTPUT_NAMES;
static const char *const BODY_INPUTS[2] = AIRSUSP_BODY_INPUT_NAMES;
static const char *const BODY_UNITS[2] = AIRSUSP_BODY_INPUT_UNITS;

void cosine_bump(const airsusp_params *p, double t, double *u, double *du) {
    double crossing = p->length / p->speed, tau = (t - p->t0) / crossing;
    if (!(0.0 < tau && tau < 1.0)) {
        *u = 0.0;
        *du = 0.0;
        return;
    }
    *u = p->height * 0.5 * (1.0 - cos(2.0 * PI * tau));
    *du = p->height * PI / crossing * sin(2.0 * PI * tau);
}

void body_init(airsusp_assembly *a, const airsusp_params *p) {
    int i;
    a->linearized = 0; /* a closed-form step of its own, neither expm nor the adaptive integrator */
    a->M = p->M;
    a->g = p->g;
    a->bump = *p;
    a->n = 3;
    for (i = 0; i < 2; i++) {
        a->input_names[i] = BODY_INPUTS[i];
        a->input_units[i] = BODY_UNITS[i];
    }
    a->n_outputs = 0;
    for (i = 0; i < AIRSUSP_BODY_N_OUTPUTS; i++) a->output_names[a->n_outputs++] = BODY_OUTPUTS[i];
}

void body_step(airsusp_assembly *a, double h, double F, double dF) {
    double z = a->y[0], v = a->y[1], a0 = F / a->M - a->g, j = dF / a->M;
    a->y[0] = z + v * h + a0 * h * h / 2.0 + j * pow(h, 3.0) / 6.0;
    a->y[1] = v + a0 * h + j * h * h / 2.0;
    a->y[2] = a->y[2] + h;
}

void body_outputs(const airsusp_assembly *a, const double *y, double F, double *out) {
    double u, du;
    cosine_bump(&a->bump, y[2], &u, &du);
    out[AIRSUSP_OUT_BODY_x] = y[0] - u;
    out[AIRSUSP_OUT_BODY_dx] = y[1] - du;
    out[AIRSUSP_OUT_BODY_z] = y[0];
    out[AIRSUSP_OUT_BODY_v] = y[1];
    out[AIRSUSP_OUT_BODY_a] = F / a->M - a->g;
    out[AIRSUSP_OUT_BODY_u] = u;
    out[AIRSUSP_OUT_BODY_du] = du;
}
