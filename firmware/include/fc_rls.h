/* Recursive least squares with forgetting (4.12) and constant-trace RLS (4.13) of the
 * rotor's voltage-to-current pulse transfer function (thesis 4.3, (4.8)-(4.11)):
 *   H_{U->I}(z) = (b1 z + b0) / (z^2 + a1 z + a0),  I_k = phi_k^T theta + e_k,
 *   phi_k = [-I_{k-1}, -I_{k-2}, U_{k-1}, U_{k-2}],  theta = [a1, a0, b1, b0].
 * Fixed size 4, no heap. Parameters of Table 4.4: firmware/shared/facts.toml [rls]
 * (FC_SHARED_RLS_RLS, FC_SHARED_RLS_CT_RLS; the core runs the latter, fc_params.rls_rotor).
 * Thesis erratum ((4.12), (4.13)): the update is theta_k = theta_{k-1} + K_k eps_k with
 * K_k = P_{k-1} phi_k / (lambda + phi_k^T P_{k-1} phi_k) (printed: eps_k P_k theta_{k-1},
 * with which theta = 0 never moves), and the covariance update divides by
 * lambda + phi^T P phi (printed: 1 + ...). Python twin: gcs.model.rls. */
#ifndef FC_RLS_H
#define FC_RLS_H

#define FC_RLS_N 4

typedef struct {
    float delta, lambda; /* P0 = delta I, forgetting factor */
    float c1, c2;        /* constant trace: P = c1 Pbar / tr(Pbar) + c2 I; c1 <= 0: (4.12) */
} fc_rls_params;

typedef struct {
    fc_rls_params p;
    float theta[FC_RLS_N];
    float P[FC_RLS_N][FC_RLS_N];
    float i_prev[2], u_prev[2]; /* I_{k-1}, I_{k-2}, U_{k-1}, U_{k-2} */
    int samples;                /* samples seen (the regressor is full after 2) */
    int resets;                 /* non-finite results: back to theta0, P0 */
} fc_rls;

/* theta0 may be NULL (zeros). */
void fc_rls_init(fc_rls *r, const fc_rls_params *p, const float theta0[FC_RLS_N]);
/* One step on the regressor phi and the new output y; returns the prediction error. */
float fc_rls_update(fc_rls *r, const float phi[FC_RLS_N], float y);
/* Shifts in the new current I_k and the voltage U_k applied over the next period, and
 * updates with the regressor of (4.10) once it is full. */
void fc_rls_feed(fc_rls *r, float current, float voltage_applied);
float fc_rls_trace(const fc_rls *r);

#endif
