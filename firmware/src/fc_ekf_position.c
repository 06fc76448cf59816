/* Motion-capture position measurement (6.3; the camera system delivers p directly,
 * (6.22)-(6.37)): h(x) = p, three scalar updates with H = e_i. */
#include <math.h>

#include "fc_ekf.h"

int fc_ekf_update_position(fc_ekf *f, fc_vec3 pos, float sigma) {
    if (!isfinite(pos.x) || !isfinite(pos.y) || !isfinite(pos.z) || !(sigma > 0.0f)) {
        f->rejected++;
        return FC_ERR_INVALID;
    }
    const float z[3] = {pos.x, pos.y, pos.z};
    int rc = 0;
    for (int i = 0; i < 3; i++) {
        float H[FC_EKF_N] = {0};
        H[FC_EKF_P + i] = 1.0f;
        const float p[3] = {f->p.x, f->p.y, f->p.z};
        rc |= fc_ekf_scalar_update(f, z[i] - p[i], H, sigma * sigma);
    }
    return rc ? FC_ERR_INVALID : 0;
}
