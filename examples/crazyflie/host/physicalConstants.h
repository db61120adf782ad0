/* Host stand-in for the firmware's physicalConstants.h. */
#ifndef NQ_HOST_PHYSICAL_CONSTANTS_H
#define NQ_HOST_PHYSICAL_CONSTANTS_H
#define GRAVITY_MAGNITUDE (9.81f)
#endif
