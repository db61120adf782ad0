/*
 * nq_map.c: the Crazyflie firmware's setpoint and state onto the neuroquad ABI, and its
 * command back as force-torque output. See nq_map.h and README.md ("Frames and units").
 */
#include "nq_map.h"

#include <math.h>
#include <string.h>

#include "physicalConstants.h"
#include "platform_defaults.h"

#define DEG (3.14159265358979323846 / 180.0)

/* Wrap to [-pi, pi). */
static double wrap_pi(double a) {
    const double two_pi = 2.0 * 3.14159265358979323846;
    return a - two_pi * floor((a + 0.5 * two_pi) / two_pi);
}

void nqcf_params(NqParams *p, double ts) {
    nq_params_default(p);
    /* Principal inertia of the Crazyflie 2.0 identified by J. Foerster, "System identification
     * of the Crazyflie 2.0 nano quadrocopter", ETH Zurich, 2015 (also the firmware's Lee
     * controller's J). */
    p->inertia[0] = 16.571710e-6;
    p->inertia[1] = 16.655602e-6;
    p->inertia[2] = 29.261652e-6;
    p->mass = CF_MASS;
    p->thrust_max = THRUST_MAX;
    p->k_s = THRUST2TORQUE;
    /* The paper's mixer is a "+" frame; the Crazyflie is an "X" with motors ARM_LENGTH from the
     * centre. A "+" arm of sqrt(2) ARM_LENGTH gives the same moment per unit of thrust
     * difference on each axis (README, "Frames and units"), so the controller's allocation
     * limits match the vehicle's; the firmware then allocates the wrench to its X motors. */
    p->arm = 1.4142135623730951 * ARM_LENGTH;
    p->rotor_height = 0.0; /* used by the simulator's flapping only, not by the controllers */
    p->gravity = GRAVITY_MAGNITUDE;
    p->ts = ts;
}

void nqcf_config(NqControllerConfig *c, double ts) {
    nq_controller_config_default(NQ_CONTROLLER_KIND_NEURAL_SMC, c);
    /* The gains are contractions per step, k = exp(-Ts / tau): keep the time constants tuned
     * at Ts = 20 ms (attitude 0.09 s, horizontal velocity 0.19 s, position 0.39 s). */
    double r = ts / 0.02;
    static const char *const GAINS[] = {"k1[0]", "k1[1]", "k1[2]", "k2[0]", "k2[1]", "k2[2]", "k3"};
    for (int i = 0; i < 7; i++) {
        double k = 0.0;
        nq_neural_smc_get(&c->neural_smc, GAINS[i], &k);
        nq_neural_smc_set(&c->neural_smc, GAINS[i], pow(k, r));
    }
    /* Moment budget of the rotational sliding mode: about what the X frame can produce about
     * one axis at hover (4 motors x 0.049 N of margin x 0.0325 m = 0.0064 N m), with margin. */
    nq_neural_smc_set(&c->neural_smc, "tau_max_nm", 0.004);
    /* 30 deg: the thrust margin (0.12 N per motor against 0.071 N at hover) allows 53. */
    nq_neural_smc_set(&c->neural_smc, "tilt_max_deg", 30.0);
}

void nqcf_state(const state_t *state, const sensorData_t *sensors, NqCfYaw *yaw, NqState *out) {
    /* The quaternion, not state->attitude: the Euler angles there use the legacy convention
     * (pitch inverted); the quaternion is the estimator's own, standard right-handed
     * body-to-world rotation. */
    double w = state->attitudeQuaternion.w, x = state->attitudeQuaternion.x;
    double y = state->attitudeQuaternion.y, z = state->attitudeQuaternion.z;
    double n = sqrt(w * w + x * x + y * y + z * z);
    if (n > 0.0) {
        w /= n, x /= n, y /= n, z /= n;
    }
    const double r00 = 1.0 - 2.0 * (y * y + z * z), r01 = 2.0 * (x * y - w * z);
    const double r02 = 2.0 * (x * z + w * y), r10 = 2.0 * (x * y + w * z);
    const double r11 = 1.0 - 2.0 * (x * x + z * z), r12 = 2.0 * (y * z - w * x);
    const double r20 = 2.0 * (x * z - w * y), r21 = 2.0 * (y * z + w * x);
    const double r22 = 1.0 - 2.0 * (x * x + y * y);

    /* 3-2-1 Euler angles of R = Rz(psi) Ry(theta) Rx(phi), the paper's rotation. */
    double s = -r20;
    s = s > 1.0 ? 1.0 : (s < -1.0 ? -1.0 : s);
    out->phi = atan2(r21, r22);
    out->theta = asin(s);
    double psi = atan2(r10, r00);
    if (!yaw->initialised) {
        yaw->initialised = 1;
        yaw->unwrapped = psi;
        yaw->reference = psi;
    } else {
        yaw->unwrapped += wrap_pi(psi - yaw->last_wrapped);
    }
    yaw->last_wrapped = psi;
    out->psi = yaw->unwrapped;

    /* Body rates: the gyro is body-frame (x forward, y left, z up), in deg/s. */
    out->p = sensors->gyro.x * DEG;
    out->q = sensors->gyro.y * DEG;
    out->r = sensors->gyro.z * DEG;

    out->x = state->position.x;
    out->y = state->position.y;
    out->z = state->position.z;

    /* Body-frame velocity u, v, w = R^T v_world. */
    const double vx = state->velocity.x, vy = state->velocity.y, vz = state->velocity.z;
    out->u = r00 * vx + r10 * vy + r20 * vz;
    out->v = r01 * vx + r11 * vy + r21 * vz;
    out->w = r02 * vx + r12 * vy + r22 * vz;
}

int nqcf_reference(const setpoint_t *sp, const NqState *x, NqCfYaw *yaw, double ts,
                   NqRefWindow *out) {
    if (sp->mode.x != modeAbs || sp->mode.y != modeAbs || sp->mode.z != modeAbs) {
        /* Not a position setpoint: hold the current heading for when one comes. */
        yaw->reference = x->psi;
        return 0;
    }
    double yaw_rate = 0.0;
    if (sp->mode.yaw == modeAbs) {
        /* The heading nearest the current one: the vehicle never turns the long way. */
        yaw->reference = x->psi + wrap_pi(sp->attitude.yaw * DEG - x->psi);
    } else if (sp->mode.yaw == modeVelocity) {
        yaw_rate = sp->attitudeRate.yaw * DEG;
        yaw->reference += yaw_rate * ts;
    }
    double p[3] = {sp->position.x, sp->position.y, sp->position.z};
    double v[3] = {0.0, 0.0, 0.0};
    if (!sp->velocity_body) {
        v[0] = sp->velocity.x, v[1] = sp->velocity.y, v[2] = sp->velocity.z;
    }
    double a[3] = {sp->acceleration.x, sp->acceleration.y, sp->acceleration.z};
    memset(out, 0, sizeof *out);
    /* The firmware hands over one sample; the block laws need k+1 and k+2. Extrapolated at
     * constant acceleration (exact for the high-level commander's piecewise polynomials within
     * one segment). */
    for (int i = 0; i < 3; i++) {
        const double t = i * ts;
        NqRefPoint *r = &out->points[i];
        for (int j = 0; j < 3; j++) {
            r->pos[j] = p[j] + v[j] * t + 0.5 * a[j] * t * t;
            r->vel[j] = v[j] + a[j] * t;
            r->acc[j] = a[j];
        }
        r->yaw = yaw->reference + yaw_rate * t;
        r->yaw_rate = yaw_rate;
    }
    return 1;
}

void nqcf_output(const NqCommand *cmd, control_t *out) {
    /* u1..u3 of eq. (5) are the moments about the body axes b1 (forward), b2 (left), b3 (up),
     * the axes of the firmware's torqueX/Y/Z; u4 is the collective thrust. */
    out->controlMode = controlModeForceTorque;
    out->thrustSi = (float)cmd->allocated.thrust;
    out->torqueX = (float)cmd->allocated.roll;
    out->torqueY = (float)cmd->allocated.pitch;
    out->torqueZ = (float)cmd->allocated.yaw;
}

void nqcf_idle(control_t *out) {
    out->controlMode = controlModeForceTorque;
    out->thrustSi = 0.0f;
    out->torqueX = 0.0f;
    out->torqueY = 0.0f;
    out->torqueZ = 0.0f;
}
