/* The one place on the vehicle side where the internal frames (ENU world, FLU body)
 * become the MAVLink wire frames (NED world, FRD body) of the standard messages.
 *   world vector  ENU (e, n, u)  -> NED (n, e, -u)
 *   body vector   FLU (f, l, u)  -> FRD (f, -l, -u)
 *   attitude      q_NED<-FRD = q_NED<-ENU (x) q_ENU<-FLU (x) q_FLU<-FRD, where
 *                 q_NED<-ENU = [0, 1/sqrt2, 1/sqrt2, 0] (pi about (x+y)/sqrt2) and
 *                 q_FLU<-FRD = [0, 1, 0, 0] (pi about x)
 *   yaw           psi_NED = pi/2 - psi_ENU, yaw rate negated. */
#ifndef SITL_FRAMES_H
#define SITL_FRAMES_H

void sitl_enu_to_ned(const float enu[3], float ned[3]);
void sitl_flu_to_frd(const float flu[3], float frd[3]);
void sitl_quat_enu_flu_to_ned_frd(const float q[4], float out[4]);
float sitl_yaw_enu_to_ned(float yaw);

#endif
