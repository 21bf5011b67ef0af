/* See ref_step.h. Plain loops over runtime sizes, as the Rust runtime does, so the comparison
 * measures the language and the code, not a specialisation to n_x = 2. */
#include "ref_step.h"

#include <math.h>

static void memberships(const ref_oc *oc, double z, double *h) {
    double h1 = (sin(z) + 1.0) / 2.0;
    h[0] = h1;
    if (oc->s > 1) h[1] = 1.0 - h1;
}

/* A_z, B_z for the held y. */
static void schedule(const ref_oc *oc, const double *y, double *h, double *az, double *bz) {
    int nx = oc->nx, nu = oc->nu;
    memberships(oc, y[0], h);
    for (int j = 0; j < nx * nx; j++) az[j] = 0.0;
    for (int j = 0; j < nx * nu; j++) bz[j] = 0.0;
    for (int i = 0; i < oc->s; i++) {
        const double *ai = oc->a + i * nx * nx, *bi = oc->b + i * nx * nu;
        for (int j = 0; j < nx * nx; j++) az[j] += h[i] * ai[j];
        for (int j = 0; j < nx * nu; j++) bz[j] += h[i] * bi[j];
    }
}

static void control_h(const ref_oc *oc, const double *h, const double *x_hat, double *u) {
    int nx = oc->nx, nu = oc->nu;
    for (int l = 0; l < nu; l++) u[l] = 0.0;
    for (int i = 0; i < oc->s; i++) {
        const double *ki = oc->k + i * nu * nx;
        for (int l = 0; l < nu; l++) {
            double kx = 0.0;
            for (int j = 0; j < nx; j++) kx += ki[l * nx + j] * x_hat[j];
            u[l] -= h[i] * kx;
        }
    }
}

void ref_control(const ref_oc *oc, const double *y, const double *x_hat, double *u) {
    double h[REF_MAX_S];
    memberships(oc, y[0], h);
    control_h(oc, h, x_hat, u);
}

void ref_comm_step(const ref_oc *oc, double *x_hat, const double *y, double h, double *u_out,
                   double *e_out) {
    int nx = oc->nx, nu = oc->nu;
    double hm[REF_MAX_S], az[REF_MAX_NX * REF_MAX_NX], bz[REF_MAX_NX * REF_MAX_NU];
    double bu[REF_MAX_NX], xd[REF_MAX_NX];
    schedule(oc, y, hm, az, bz);
    control_h(oc, hm, x_hat, u_out);
    double cx0 = 0.0;
    for (int j = 0; j < nx; j++) cx0 += oc->c[j] * x_hat[j];
    e_out[0] = y[0] - cx0;
    for (int i = 0; i < nx; i++) {
        double acc = 0.0;
        for (int l = 0; l < nu; l++) acc += bz[i * nu + l] * u_out[l];
        bu[i] = acc;
    }
    double n = ceil(h / oc->dt - 1e-9);
    int steps = n < 1.0 ? 1 : (int)n;
    double dt = h / steps;
    for (int k = 0; k < steps; k++) {
        /* Linear part of (31): xd = A_z x + B_z u + G1 e, e = y - C x. */
        double cx = 0.0;
        for (int j = 0; j < nx; j++) cx += oc->c[j] * x_hat[j];
        double e = y[0] - cx;
        for (int i = 0; i < nx; i++) {
            double acc = bu[i] + oc->g1[i] * e;
            for (int j = 0; j < nx; j++) acc += az[i * nx + j] * x_hat[j];
            xd[i] = acc;
        }
        if (oc->injection == 1) {
            /* Implicit sign (n_y = 1): predictor w, r = y - C w, e+ = r - dt m sign(e+). */
            double w[REF_MAX_NX], cw = 0.0;
            for (int i = 0; i < nx; i++) {
                w[i] = x_hat[i] + dt * xd[i];
                cw += oc->c[i] * w[i];
            }
            double r = y[0] - cw, dm = dt * oc->m, en;
            if (fabs(r) <= dm) en = 0.0;
            else en = r > 0.0 ? r - dm : r + dm;
            for (int i = 0; i < nx; i++) x_hat[i] = w[i] + oc->g2[i] * (r - en);
        } else {
            /* -G2 N = G2 m e / |e| (explicit) or e / max(|e|, eps) (boundary layer). */
            double den = fabs(e);
            if (oc->injection == 2 && den < oc->eps) den = oc->eps;
            double inj = den > 0.0 ? oc->m * e / den : 0.0;
            for (int i = 0; i < nx; i++) x_hat[i] += dt * (xd[i] + oc->g2[i] * inj);
        }
    }
}
