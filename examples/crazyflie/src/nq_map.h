/*
 * nq_map.h: conversions between the Crazyflie firmware's types (stabilizer_types.h) and the
 * neuroquad C ABI (neuroquad.h). Pure functions, no firmware services: the host test
 * (../host/map_test.c) runs them against a stand-in of the firmware's types.
 *
 * Frames and units (README.md, "Frames and units", has the derivations):
 *   firmware                                   neuroquad (x1..x12 of the paper)
 *   state->attitudeQuaternion (w,x,y,z),       phi, theta, psi: 3-2-1 Euler angles of the same
 *     body FLU -> world, standard signs          rotation, rad, psi unwrapped
 *   state->attitude.pitch (deg, inverted)      not used (legacy sign)
 *   sensors->gyro (deg/s, body FLU)            p, q, r (rad/s)
 *   state->position (m, world, z up)           x, y, z
 *   state->velocity (m/s, world)               u, v, w = R^T v (body frame)
 *   setpoint position/velocity/acceleration    reference window k, k+1, k+2, extrapolated
 *     (world), attitude.yaw (deg)                at constant acceleration; yaw unwrapped
 *   NqCommand.allocated (u1..u4 of eq. 5)      control->thrustSi (N), torqueX/Y/Z (N m),
 *                                                controlModeForceTorque
 */
#ifndef NQ_MAP_H
#define NQ_MAP_H

#include "neuroquad.h"
#include "stabilizer_types.h"

/* Control period of the neural controller: 100 Hz (every 10th stabilizer tick). */
#define NQ_CF_RATE_HZ 100

/* Continuous yaw: the firmware's yaw lives in (-pi, pi], the controller wants it unwrapped. */
typedef struct {
    int initialised;
    double last_wrapped; /* the previous sample's yaw in (-pi, pi], rad */
    double unwrapped;    /* continuous yaw, rad */
    double reference;    /* continuous yaw reference, rad (integrated in yaw-rate mode) */
} NqCfYaw;

/* The Crazyflie 2.x as the controller's nominal model, for a control period `ts`. */
void nqcf_params(NqParams *p, double ts);

/* neural-smc's defaults carried to the Crazyflie: the per-step gains rescaled to `ts` (same
 * time constants as at the paper's 20 ms), the moment budget and tilt limit of a 30 g vehicle. */
void nqcf_config(NqControllerConfig *c, double ts);

/* The firmware's estimate as the paper's state x1..x12. */
void nqcf_state(const state_t *state, const sensorData_t *sensors, NqCfYaw *yaw, NqState *out);

/* The reference window for the state `x` from a position setpoint. Returns 1 for a setpoint
 * the controller flies (x, y and z in modeAbs), 0 otherwise (the caller idles the motors). */
int nqcf_reference(const setpoint_t *sp, const NqState *x, NqCfYaw *yaw, double ts,
                   NqRefWindow *out);

/* The command as force-torque output (the firmware allocates it to its X-frame motors). */
void nqcf_output(const NqCommand *cmd, control_t *out);

/* Zero force and torque (motors idle). */
void nqcf_idle(control_t *out);

#endif
