/* Hand-written C reference of one controller communication step (bench only): the observer (31)
 * with the injection (19) integrated over h in ceil(h/dt) sub-steps, then the controller (34).
 * Same arithmetic as ts_model::runtime::ObserverController (control + step), without its checks
 * (finite values, divergence), for the paper's model: memberships h1 = (sin z + 1)/2, h2 = 1 - h1, z = y[0]. */
#ifndef TSFMU_REF_STEP_H
#define TSFMU_REF_STEP_H

#define REF_MAX_NX 8
#define REF_MAX_NU 4
#define REF_MAX_S 2

typedef struct {
    int nx, nu, s; /* n_y = 1 */
    /* Row-major: A_i (s x nx x nx), B_i (s x nx x nu), C (1 x nx), G1, G2 (nx x 1), K_i (nu x nx). */
    double a[REF_MAX_S * REF_MAX_NX * REF_MAX_NX];
    double b[REF_MAX_S * REF_MAX_NX * REF_MAX_NU];
    double c[REF_MAX_NX];
    double g1[REF_MAX_NX];
    double g2[REF_MAX_NX];
    double k[REF_MAX_S * REF_MAX_NU * REF_MAX_NX];
    double m;   /* alpha ||P21|| P21^-1 (n_y = 1: alpha) */
    double dt;  /* internal step */
    double eps; /* boundary layer */
    int injection; /* 0 explicit, 1 implicit, 2 boundary layer (Injection::code) */
} ref_oc;

/* u = -K_z(y) x_hat (34). */
void ref_control(const ref_oc *oc, const double *y, const double *x_hat, double *u);

/* One communication step of the controller, the least work a master needs: the outputs at t_k,
 * u_out = -K_z(y) x_hat (34) and e_out = y - C x_hat, then x_hat over [t_k, t_k + h] with y and
 * u_out held. */
void ref_comm_step(const ref_oc *oc, double *x_hat, const double *y, double h, double *u_out,
                   double *e_out);

#endif
