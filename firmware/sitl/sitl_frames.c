#include "sitl_frames.h"

#include <math.h>

void sitl_enu_to_ned(const float enu[3], float ned[3]) {
    float e = enu[0], n = enu[1], u = enu[2];
    ned[0] = n;
    ned[1] = e;
    ned[2] = -u;
}

void sitl_flu_to_frd(const float flu[3], float frd[3]) {
    float l = flu[1], u = flu[2];
    frd[0] = flu[0];
    frd[1] = -l;
    frd[2] = -u;
}

static void qmul(const float a[4], const float b[4], float o[4]) {
    o[0] = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3];
    o[1] = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2];
    o[2] = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1];
    o[3] = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0];
}

void sitl_quat_enu_flu_to_ned_frd(const float q[4], float out[4]) {
    const float s = 0.70710678118654752f;
    const float ned_enu[4] = {0.0f, s, s, 0.0f};
    const float flu_frd[4] = {0.0f, 1.0f, 0.0f, 0.0f};
    float t[4];
    qmul(ned_enu, q, t);
    qmul(t, flu_frd, out);
    if (out[0] < 0.0f) { /* one sign convention on the wire: w >= 0 */
        for (int i = 0; i < 4; i++) out[i] = -out[i];
    }
}

float sitl_yaw_enu_to_ned(float yaw) {
    float y = 1.57079632679489662f - yaw;
    return atan2f(sinf(y), cosf(y));
}
