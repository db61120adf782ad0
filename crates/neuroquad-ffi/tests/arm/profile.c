/*
 * profile.c: the estimator's IMU step and a delayed position fix on the flight build, between
 * the calls of marker_begin() and marker_end(), for profile.sh to count the instructions each
 * function executes there (window 0: ten IMU samples of a full history; window 1: one fix
 * 4 ms late, with its replay). The inputs are trace.c's.
 */
#include "neuroquad.h"

#include <stdio.h>
#include <string.h>

static _Alignas(NQ_ESTIMATOR_CONTEXT_ALIGN) unsigned char est_mem[NQ_ESTIMATOR_SMALL_CONTEXT_MAX];

__attribute__((noinline)) void marker_begin(void);
__attribute__((noinline)) void marker_end(void);
__attribute__((noinline)) void marker_begin(void) { __asm__ volatile("nop"); }
__attribute__((noinline)) void marker_end(void) { __asm__ volatile("nop"); }

int main(void) {
    NqEstimatorConfig ec;
    NqEstimatorInit ei;
    memset(&ei, 0, sizeof ei);
    ei.state.z = 1.0;
    ei.state.psi = 0.25;
    nq_estimator_config_default(&ec);
    ei.std = ec.initial_std;
    if (nq_estimator_init(est_mem, sizeof est_mem, NQ_ESTIMATOR_HISTORY_SMALL, &ec, &ei) !=
        NQ_STATUS_OK) {
        printf("init failed\n");
        return 1;
    }
    NqEstimator *e = (NqEstimator *)est_mem;
    NqUpdateReport rep;
    for (int k = 0; k < 60; k++) {
        double s = 0.0078125 * (double)(k % 13) - 0.046875;
        NqImuSample imu = {{0.01 + 0.5 * s, -0.02, 0.03 - s}, {0.25 * s, -0.125, 9.8125 + s},
                           0.002};
        if (k == 40) marker_begin();
        nq_estimator_propagate(e, &imu);
        if (k == 49) marker_end();
        if (k == 59) {
            NqPositionMeasurement m = {{0.001 * s, -0.002, 1.0 + 0.5 * s}, {0.05, 0.05, 0.05},
                                       0.004};
            marker_begin();
            nq_estimator_update_position(e, &m, &rep);
            marker_end();
        }
    }
    printf("DONE\n");
    return 0;
}
