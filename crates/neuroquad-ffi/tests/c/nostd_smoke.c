/*
 * nostd_smoke.c: the flight build of the ABI (`--no-default-features --features
 * panic-handler`: no_std, no heap, no catch_unwind) linked into a C program. Every controller
 * kind is initialised in a static buffer and stepped on a hover with a slowly moving
 * reference; the hover command must hold the weight (sum of thrusts = m g within 2 %), bad
 * input must come back as its status, and both estimators (the replaying one and the
 * delayed-horizon one) must initialise in static memory, hold a vehicle at rest and fuse a fix.
 *
 * Built and run by .ci/run:
 *   cc -std=c11 -Wall -Wextra -Werror -pedantic -Icrates/neuroquad-ffi/include \
 *      crates/neuroquad-ffi/tests/c/nostd_smoke.c target/nostd/debug/libneuroquad_ffi.a -lm
 */
#include "neuroquad.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

static _Alignas(NQ_CONTROLLER_CONTEXT_ALIGN) unsigned char mem[NQ_CONTROLLER_CONTEXT_MAX];
static _Alignas(NQ_ESTIMATOR_CONTEXT_ALIGN) unsigned char est_mem[NQ_ESTIMATOR_SMALL_CONTEXT_MAX];
static _Alignas(NQ_HORIZON_CONTEXT_ALIGN) unsigned char hor_mem[NQ_HORIZON_CONTEXT_MAX];

/* The host's precompiled `core` is built for unwinding and refers to the unwinder's
 * personality routine even in a panic = "abort" build; nothing here unwinds, so a stand-in
 * that is never called satisfies the linker. Bare-metal targets (thumbv7em-none-eabihf) ship
 * a `core` built with panic = "abort" and need no such symbol. */
void rust_eh_personality(void);
void rust_eh_personality(void) {}

static int failures = 0;

static void expect(int ok, const char *what) {
    if (!ok) {
        fprintf(stderr, "FAILED: %s\n", what);
        failures++;
    }
}

static void expect_status(NqStatus got, NqStatus want, const char *what) {
    if (got != want) {
        fprintf(stderr, "FAILED: %s: got %d (%s), want %d (%s)\n", what, (int)got,
                nq_status_str(got), (int)want, nq_status_str(want));
        failures++;
    }
}

static void hover_window(NqRefWindow *w, double x) {
    memset(w, 0, sizeof *w);
    for (int i = 0; i < 3; i++) {
        w->points[i].pos[0] = x;
        w->points[i].pos[2] = 1.0;
    }
}

int main(void) {
    NqParams p;
    expect_status(nq_params_default(&p), NQ_STATUS_OK, "params");
    expect(nq_controller_size() <= sizeof mem, "context fits NQ_CONTROLLER_CONTEXT_MAX");

    for (uint32_t kind = 0; kind < nq_controller_kind_count(); kind++) {
        NqControllerConfig c;
        expect_status(nq_controller_config_default(kind, &c), NQ_STATUS_OK, "config default");
        expect_status(nq_controller_init(mem, sizeof mem, kind, &p, &c), NQ_STATUS_OK, "init");
        NqController *ctx = (NqController *)mem;
        NqState x;
        memset(&x, 0, sizeof x);
        x.z = 1.0;
        NqRefWindow w;
        hover_window(&w, 0.0);
        NqThrusts applied = {{3.5, 3.5, 3.5, 3.5}};
        NqCommand cmd;
        double total = 0.0;
        for (int k = 0; k < 200; k++) {
            hover_window(&w, 1e-4 * k);
            expect_status(nq_controller_step(ctx, &x, &w, &applied, &cmd), NQ_STATUS_OK, "step");
            if (k == 0) {
                total = cmd.thrusts.thrust[0] + cmd.thrusts.thrust[1] + cmd.thrusts.thrust[2] +
                        cmd.thrusts.thrust[3];
            }
            applied = cmd.thrusts;
        }
        double weight = p.mass * p.gravity;
        if (fabs(total - weight) > 0.02 * weight) {
            fprintf(stderr, "%s: hover thrust %.4f N for a weight of %.4f N\n",
                    nq_controller_kind_name(kind), total, weight);
            failures++;
        }
        /* Bad input, refused with its status. */
        NqState bad = x;
        bad.r = NAN;
        expect_status(nq_controller_step(ctx, &bad, &w, &applied, &cmd), NQ_STATUS_NON_FINITE_STATE,
                      "NaN state");
        bad = x;
        bad.theta = 1.5707963267948966;
        expect_status(nq_controller_step(ctx, &bad, &w, &applied, &cmd),
                      NQ_STATUS_SINGULAR_ATTITUDE, "singular attitude");
        expect_status(nq_controller_step(ctx, &x, NULL, &applied, &cmd), NQ_STATUS_NULL_POINTER,
                      "NULL window");
        double tel[NQ_MAX_SIGNALS];
        uint32_t n = nq_controller_signal_count(ctx);
        expect(n > 0 && n <= NQ_MAX_SIGNALS, "signal count");
        expect_status(nq_controller_telemetry(ctx, tel, n - 1), NQ_STATUS_BUFFER_TOO_SMALL,
                      "short telemetry buffer");
        expect_status(nq_controller_telemetry(ctx, tel, n), NQ_STATUS_OK, "telemetry");
        NqSignal s;
        expect_status(nq_controller_signal(ctx, 0, &s), NQ_STATUS_OK, "signal 0");
        printf("%-20s hover thrust %.4f N (weight %.4f N), %u signals, first `%s` [%s]\n",
               nq_controller_kind_name(kind), total, weight, (unsigned)n, s.name, s.unit);
    }
    expect_status(nq_controller_init(mem + 1, sizeof mem - 1, 0, &p, NULL), NQ_STATUS_MISALIGNED,
                  "misaligned");
    expect_status(nq_controller_init(mem, 16, 0, &p, NULL), NQ_STATUS_BUFFER_TOO_SMALL, "short");

    /* The estimator in static memory. */
    NqEstimatorConfig ec;
    NqEstimatorInit ei;
    memset(&ei, 0, sizeof ei);
    ei.state.z = 1.0;
    expect_status(nq_estimator_config_default(&ec), NQ_STATUS_OK, "estimator config");
    ei.std = ec.initial_std;
    expect(nq_estimator_size(NQ_ESTIMATOR_HISTORY_SMALL) <= sizeof est_mem, "estimator fits");
    expect_status(nq_estimator_init(est_mem, sizeof est_mem, NQ_ESTIMATOR_HISTORY_SMALL, &ec, &ei),
                  NQ_STATUS_OK, "estimator init");
    NqEstimator *e = (NqEstimator *)est_mem;
    NqImuSample imu = {{0.0, 0.0, 0.0}, {0.0, 0.0, 10.0}, 0.002};
    for (int k = 0; k < 100; k++) {
        expect_status(nq_estimator_propagate(e, &imu), NQ_STATUS_OK, "propagate");
    }
    NqState est;
    expect_status(nq_estimator_state(e, &est), NQ_STATUS_OK, "estimator state");
    expect(fabs(est.z - 1.0) < 1e-9, "at rest, the estimate stays put");
    imu.dt = 0.0;
    expect_status(nq_estimator_propagate(e, &imu), NQ_STATUS_BAD_INTERVAL, "dt = 0");

    /* The delayed-horizon filter in static memory: 500 Hz IMU, fusion at 100 Hz, a horizon
     * 20 ms behind; a mocap frame 8 ms old every 10 ms. */
    NqHorizonConfig hc;
    expect_status(nq_horizon_config_default(&hc), NQ_STATUS_OK, "horizon config");
    /* The core's f32 values widened: within a float's rounding of 10 and 20 ms. */
    expect(fabs(hc.fusion_period_s - 0.01) < 1e-9 && fabs(hc.delay_s - 0.02) < 1e-9,
           "horizon defaults");
    expect(nq_horizon_size() <= sizeof hor_mem, "horizon filter fits NQ_HORIZON_CONTEXT_MAX");
    expect_status(nq_horizon_init(hor_mem + 4, sizeof hor_mem - 4, &hc, &ei), NQ_STATUS_MISALIGNED,
                  "horizon misaligned");
    expect_status(nq_horizon_init(hor_mem, sizeof hor_mem, &hc, &ei), NQ_STATUS_OK, "horizon init");
    NqHorizon *h = (NqHorizon *)hor_mem;
    NqEstimatorStd sd0, sd1;
    expect_status(nq_horizon_std(h, &sd0), NQ_STATUS_OK, "horizon std");
    imu.dt = 0.002;
    for (int k = 1; k <= 100; k++) {
        expect_status(nq_horizon_propagate(h, &imu), NQ_STATUS_OK, "horizon propagate");
        if (k % 5 == 0) {
            NqPoseMeasurement f = {{0.0, 0.0, 1.0}, {0.01, 0.01, 0.01}, {1.0, 0.0, 0.0, 0.0},
                                   0.01, 0.008};
            expect_status(nq_horizon_update_pose(h, &f), NQ_STATUS_OK, "horizon pose");
        }
    }
    expect_status(nq_horizon_state(h, &est), NQ_STATUS_OK, "horizon state");
    expect(fabs(est.z - 1.0) < 1e-6 && fabs(est.x) < 1e-6, "at rest, the horizon filter stays put");
    double t = 0.0, th = 0.0;
    expect_status(nq_horizon_time(h, &t), NQ_STATUS_OK, "horizon time");
    expect_status(nq_horizon_horizon_time(h, &th), NQ_STATUS_OK, "horizon horizon time");
    expect(t - th >= 0.02 - 1e-6 && t - th <= 0.03 + 1e-6, "the horizon 20-30 ms behind");
    NqHorizonFixes fx;
    expect_status(nq_horizon_fixes(h, &fx), NQ_STATUS_OK, "horizon fixes");
    /* 20 frames sent; those of the last 20-30 ms wait for the horizon. */
    expect(fx.fused >= 17 && fx.fused <= 18 && fx.rejected == 0, "frames fused at the horizon");
    expect_status(nq_horizon_std(h, &sd1), NQ_STATUS_OK, "horizon std");
    expect(sd1.position[0] < 0.5 * sd0.position[0], "the frames shrink the position std");
    NqPositionMeasurement old = {{0.0, 0.0, 1.0}, {0.01, 0.01, 0.01}, 0.05};
    expect_status(nq_horizon_update_position(h, &old), NQ_STATUS_TOO_OLD, "fix behind the horizon");
    imu.dt = 0.0;
    expect_status(nq_horizon_propagate(h, &imu), NQ_STATUS_BAD_INTERVAL, "horizon dt = 0");
    expect_status(nq_horizon_propagate((NqHorizon *)est_mem, &imu), NQ_STATUS_NOT_INITIALISED,
                  "an estimator context is not a horizon filter");
    printf("horizon filter: %u frames fused, position std %.4f m (from %.4f), horizon %.3f s "
           "behind\n",
           (unsigned)fx.fused, sd1.position[0], sd0.position[0], t - th);

    if (failures) {
        fprintf(stderr, "%d failure(s)\n", failures);
        return 1;
    }
    printf("no_std staticlib: every kind flies from static memory; controller context %zu B, "
           "estimator (16) %zu B, horizon filter %zu B\n",
           nq_controller_size(), nq_estimator_size(NQ_ESTIMATOR_HISTORY_SMALL), nq_horizon_size());
    return 0;
}
