/*
 * Host stand-in for the Crazyflie firmware's stabilizer_types.h: only the types and fields
 * nq_map.c uses, declared from the firmware's documented interface (names, types, units) so
 * the mapping can be compiled and tested on a PC (.ci/run). The firmware build uses the
 * firmware's own header, never this one.
 */
#ifndef NQ_HOST_STABILIZER_TYPES_H
#define NQ_HOST_STABILIZER_TYPES_H

#include <stdbool.h>
#include <stdint.h>

typedef uint32_t stabilizerStep_t;

typedef struct {
    uint32_t timestamp;
    float roll, pitch, yaw; /* deg; in state_t the legacy convention (pitch inverted) */
} attitude_t;

struct vec3_s {
    uint32_t timestamp;
    float x, y, z;
};
typedef struct vec3_s point_t;    /* m */
typedef struct vec3_s velocity_t; /* m/s */
typedef struct vec3_s acc_t;      /* m/s^2 (Gs in state_t) */
typedef struct vec3_s jerk_t;     /* m/s^3 */

typedef struct {
    float x, y, z, w;
} quaternion_t;

typedef struct {
    float x, y, z;
} Axis3f;

typedef struct {
    Axis3f acc;  /* Gs */
    Axis3f gyro; /* deg/s, body frame */
    Axis3f mag;  /* gauss */
} sensorData_t;

typedef struct {
    attitude_t attitude;             /* deg, legacy convention (pitch inverted) */
    quaternion_t attitudeQuaternion; /* body to world, standard convention */
    point_t position;                /* m, world, z up */
    velocity_t velocity;             /* m/s, world */
    acc_t acc;                       /* Gs */
} state_t;

typedef enum {
    controlModeLegacy = 0,
    controlModeForceTorque = 1,
    controlModeForce = 2,
} control_mode_t;

typedef struct {
    float thrustSi; /* N */
    float torqueX, torqueY, torqueZ; /* N m, body axes */
    control_mode_t controlMode;
} control_t;

typedef enum { modeDisable = 0, modeAbs, modeVelocity } stab_mode_t;

typedef struct {
    stab_mode_t x, y, z, roll, pitch, yaw, quat;
} setpoint_mode_t;

typedef struct {
    uint32_t timestamp;
    attitude_t attitude;     /* deg */
    attitude_t attitudeRate; /* deg/s */
    quaternion_t attitudeQuaternion;
    float thrust;
    point_t position;     /* m */
    velocity_t velocity;  /* m/s */
    acc_t acceleration;   /* m/s^2 */
    jerk_t jerk;          /* m/s^3 */
    bool velocity_body;   /* velocity in the body frame instead of the world frame */
    setpoint_mode_t mode;
} setpoint_t;

#define RATE_MAIN_LOOP 1000
#define RATE_DO_EXECUTE(RATE_HZ, TICK) ((TICK % (RATE_MAIN_LOOP / RATE_HZ)) == 0)

#endif
