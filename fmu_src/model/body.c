/* body.py: the sprung body of a toolchain coupling, a mass M under gravity g pushed up by the total
   strut force F, over a cosine bump road it carries. M z'' = F - M g (z from static equilibrium);
   over a step the force is the ramp F + dF tau and the step is the closed form of that motion.
   State: z [m], v [m/s] and the time t [s] (the road is a function of it). */
#include "airsusp_model.h"

#include <math.h>
#include <string.h>

#define PI 3.141592653589793

static const char *const BODY_OUTPUTS[] = {"x", "dx", "z", "v", "a", "u", "du"};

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
    a->input_names[0] = "F";
    a->input_names[1] = "dF";
    a->input_units[0] = "N";
    a->input_units[1] = "N/s";
    a->n_outputs = 0;
    for (i = 0; i < 7; i++) a->output_names[a->n_outputs++] = BODY_OUTPUTS[i];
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
    out[0] = y[0] - u;
    out[1] = y[1] - du;
    out[2] = y[0];
    out[3] = y[1];
    out[4] = F / a->M - a->g;
    out[5] = u;
    out[6] = du;
}
