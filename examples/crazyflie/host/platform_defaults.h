/* Host stand-in for the firmware's platform_defaults.h: the Crazyflie 2.1 constants nq_map.c
 * reads (the firmware's values for the standard motors and propellers). */
#ifndef NQ_HOST_PLATFORM_DEFAULTS_H
#define NQ_HOST_PLATFORM_DEFAULTS_H
#define ARM_LENGTH 0.046f            /* m, centre to motor */
#define CF_MASS 0.029f               /* kg */
#define THRUST_MAX 0.12f             /* N per motor */
#define THRUST2TORQUE 0.007350862856566459f /* m, yaw moment per newton */
#endif
