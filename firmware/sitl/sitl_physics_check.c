/* Shared-vector cross-check helper: reads lines "params x0..x12 T tx ty tz" on stdin
 * and prints the 13 derivatives of sitl_rigid_deriv, so a Python test can compare
 * them with gcs.model.rigid_body.quaternion_dynamics on the same vectors. A line
 * "step params x0..x12 w1..w4 dt" prints the 17-state after one sitl_body_step with
 * rotor speeds at w (command w). */
#include <stdio.h>
#include <string.h>

#include "sitl_physics.h"

int main(void) {
    char name[64];
    while (scanf("%63s", name) == 1) {
        int stepping = strcmp(name, "step") == 0;
        if (stepping && scanf("%63s", name) != 1) return 1;
        const fc_params *p = fc_params_by_name(name);
        if (!p) {
            fprintf(stderr, "unknown params %s\n", name);
            return 2;
        }
        sitl_body_params bp;
        sitl_body_params_from(&bp, p);
        double x[SITL_NX] = {0}, u[4], dx[13], dt = 0.0;
        for (int i = 0; i < 13; i++)
            if (scanf("%lf", &x[i]) != 1) return 1;
        for (int i = 0; i < 4; i++)
            if (scanf("%lf", &u[i]) != 1) return 1;
        if (stepping) {
            if (scanf("%lf", &dt) != 1) return 1;
            sitl_body b;
            memset(&b, 0, sizeof(b));
            memcpy(b.x, x, 13 * sizeof(double));
            for (int i = 0; i < 4; i++) b.x[SITL_R + i] = u[i];
            sitl_body_step(&bp, &b, u, dt);
            for (int i = 0; i < SITL_NX; i++) printf("%.17g%c", b.x[i], i + 1 < SITL_NX ? ' ' : '\n');
        } else {
            sitl_rigid_deriv(&bp, x, u, dx);
            for (int i = 0; i < 13; i++) printf("%.17g%c", dx[i], i < 12 ? ' ' : '\n');
        }
        fflush(stdout);
    }
    return 0;
}
