/*
 * measure.c: what the C ABI costs, measured from C, printed as the Markdown tables of the book's
 * results/c-abi.md and the crate README (never run by tests):
 *
 *   measure sizes   the context sizes and the stack each entry point uses, found by painting the
 *                   stack below the caller with a pattern and finding the deepest byte
 *                   overwritten: the same for a given build on any machine (CI checks it)
 *   measure times   the per-step time of nq_controller_step replaying the first 2000
 *                   observations of `rossler` (and, for se3-tuned and neural-smc-vehicle with a
 *                   lag and delay to compensate, of `circle_wind_real`, se3-tuned's attitude
 *                   loop at 10 rad/s), as the divan bench `cargo bench -p neuroquad-ffi --bench
 *                   abi` does: the best of 40 replays, one machine's numbers
 *
 * crates/neuroquad-ffi/tests/c/measure.sh builds it against the release staticlib and writes
 * (--write) or checks (--check, sizes only) the blocks of both pages. Stack depths are those of
 * the host (x86-64) release build; a Thumb-2 build differs (examples/crazyflie/MEASURED.md).
 */
#define _POSIX_C_SOURCE 199309L
#include "neuroquad.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define STEPS 2000
#define REPEAT 40
#define PAINT (1u << 20)
#define STACK_STEPS 50

static _Alignas(NQ_CONTROLLER_CONTEXT_ALIGN) unsigned char ctrl_mem[NQ_CONTROLLER_CONTEXT_MAX];

static void check(NqStatus s, const char *what) {
    if (s != NQ_STATUS_OK) {
        fprintf(stderr, "%s: %s\n", what, nq_status_str(s));
        exit(1);
    }
}

/* Paint (mode 0) or measure (mode 1) the stack region below the caller's frame. Called twice
 * from the same frame, the array sits at the same addresses both times; reading it
 * "uninitialised" in mode 1 is the point. */
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
__attribute__((noinline)) static size_t stack_probe(int mode) {
    volatile unsigned char buf[PAINT];
    if (mode == 0) {
        for (size_t i = 0; i < PAINT; i++) {
            buf[i] = 0xcd;
        }
        return 0;
    }
    size_t i = 0;
    while (i < PAINT && buf[i] == 0xcd) {
        i++;
    }
    return PAINT - i;
}

static double now(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}

typedef struct {
    NqState x;
    NqRefWindow r;
    NqThrusts a;
} Obs;

static Obs obs[STEPS];

/* Record the observations of `scenario` (with `n_set` settings) flown by `kind` through the
 * ABI. The whole scenario is loaded (a shorter rossler would put its payload steps after the
 * end, which is refused); only the first STEPS steps are flown. */
static void record(const char *scenario, const char *const *set, size_t n_set, uint32_t kind,
                   NqParams *p, NqControllerConfig *c) {
    char err[256];
    NqSim *sim;
    if (nq_sim_new(NQ_SCENARIO_SOURCE_BUILTIN, scenario, set, n_set, &sim, err, sizeof err)) {
        fprintf(stderr, "%s\n", err);
        exit(1);
    }
    uint64_t seed;
    check(nq_sim_seed(sim, &seed), "seed");
    check(nq_sim_controller_setup(sim, kind, seed, p, c), "setup");
    check(nq_controller_init(ctrl_mem, sizeof ctrl_mem, kind, p, c), "init");
    NqController *ctx = (NqController *)ctrl_mem;
    for (int k = 0; k < STEPS; k++) {
        NqObservation o;
        NqCommand cmd;
        check(nq_sim_observe(sim, &o), "observe");
        obs[k].x = o.state;
        obs[k].r = o.reference;
        obs[k].a = o.applied;
        check(nq_controller_step(ctx, &o.state, &o.reference, &o.applied, &cmd), "step");
        check(nq_sim_step(sim, &cmd.thrusts, NULL), "sim step");
    }
    nq_sim_free(sim);
}

static const char *const CIRCLE_REAL_SET[] = {"controller.se3_tuned.att_wn_rad_s=10"};

static void time_steps(uint32_t kind, int real) {
    NqParams p;
    NqControllerConfig c;
    if (real) {
        record("circle_wind_real", CIRCLE_REAL_SET, 1, kind, &p, &c);
    } else {
        record("rossler", NULL, 0, kind, &p, &c);
    }
    NqController *ctx = (NqController *)ctrl_mem;
    NqCommand cmd;
    double best = 1e9;
    for (int rep = 0; rep < REPEAT; rep++) {
        check(nq_controller_init(ctrl_mem, sizeof ctrl_mem, kind, &p, &c), "init");
        double t0 = now();
        for (int k = 0; k < STEPS; k++) {
            check(nq_controller_step(ctx, &obs[k].x, &obs[k].r, &obs[k].a, &cmd), "step");
        }
        double per = (now() - t0) / STEPS;
        if (per < best) {
            best = per;
        }
    }
    printf("| `%s` | `%s`%s | %.0f |\n", nq_controller_kind_name(kind),
           real ? "circle_wind_real" : "rossler", real ? " (lag and delay believed)" : "",
           best * 1e9);
}

/* The stack of init and step; `real`: believing circle_wind_real's lag and delay (se3-tuned:
 * the predictor runs; neural-smc-vehicle: delay and lag compensation run). Uses the
 * observations of the last time_steps. */
static void stack_of_controller(uint32_t kind, int real) {
    NqParams p;
    NqControllerConfig c;
    NqCommand cmd;
    check(nq_params_default(&p), "params");
    check(nq_controller_config_default(kind, &c), "config");
    if (real) {
        c.se3_tuned.belief.time_constant_s = 0.05;
        c.se3_tuned.belief.delay_steps = 1;
        c.neural_smc.actuator.time_constant_s = 0.05;
        c.neural_smc.actuator.delay_steps = 1;
    }
    stack_probe(0);
    check(nq_controller_init(ctrl_mem, sizeof ctrl_mem, kind, &p, &c), "init");
    size_t init = stack_probe(1);
    NqController *ctx = (NqController *)ctrl_mem;
    size_t step = 0;
    for (int k = 0; k < STACK_STEPS; k++) {
        stack_probe(0);
        check(nq_controller_step(ctx, &obs[k].x, &obs[k].r, &obs[k].a, &cmd), "step");
        size_t s = stack_probe(1);
        step = s > step ? s : step;
    }
    stack_probe(0);
    check(nq_controller_reset(ctx), "reset");
    size_t reset = stack_probe(1);
    printf("| `%s` | %s | %zu | %zu | %zu |\n", nq_controller_kind_name(kind),
           real ? "a lag and a period of delay" : "ideal", init, step, reset);
}

static void stack_of_estimator(uint32_t history, size_t bound) {
    size_t size = nq_estimator_size(history);
    void *mem = aligned_alloc(8, (size + 7) / 8 * 8);
    NqEstimatorConfig cfg;
    NqEstimatorInit init;
    memset(&init, 0, sizeof init);
    init.state.z = 1.0;
    check(nq_estimator_config_default(&cfg), "config");
    init.std = cfg.initial_std;
    stack_probe(0);
    check(nq_estimator_init(mem, size, history, &cfg, &init), "estimator init");
    size_t s_init = stack_probe(1);
    NqEstimator *e = mem;
    NqImuSample imu = {{0.01, -0.02, 0.1}, {0.1, 0.0, 10.0}, 0.002};
    size_t s_prop = 0;
    for (uint32_t k = 0; k < history + 4; k++) {
        stack_probe(0);
        check(nq_estimator_propagate(e, &imu), "propagate");
        size_t s = stack_probe(1);
        s_prop = s > s_prop ? s : s_prop;
    }
    /* The oldest latency the history covers: the longest replay. */
    double lat;
    check(nq_estimator_max_latency(e, &lat), "latency");
    NqPositionMeasurement m = {{0.0, 0.0, 1.0}, {0.01, 0.01, 0.01}, lat};
    NqUpdateReport rep;
    stack_probe(0);
    check(nq_estimator_update_position(e, &m, &rep), "update");
    size_t s_upd = stack_probe(1);
    printf("| %u | %zu (bound %zu) | %zu | %zu | %zu (a %u-interval replay) |\n",
           (unsigned)history, size, bound, s_init, s_prop, s_upd, (unsigned)rep.replayed);
    free(mem);
}

/* The delayed-horizon filter: 500 Hz samples for 100 ms (ten fusion intervals, the horizon
 * consuming from the sixth on), a mocap frame every 10 ms fused at the horizon. */
static void stack_of_horizon(void) {
    size_t size = nq_horizon_size();
    void *mem = aligned_alloc(8, (size + 7) / 8 * 8);
    NqHorizonConfig cfg;
    NqEstimatorInit init;
    memset(&init, 0, sizeof init);
    init.state.z = 1.0;
    check(nq_horizon_config_default(&cfg), "horizon config");
    init.std = cfg.filter.initial_std;
    stack_probe(0);
    check(nq_horizon_init(mem, size, &cfg, &init), "horizon init");
    size_t s_init = stack_probe(1);
    NqHorizon *h = mem;
    NqImuSample imu = {{0.01, -0.02, 0.1}, {0.1, 0.0, 10.0}, 0.002};
    NqPoseMeasurement f = {{0.0, 0.0, 1.0}, {0.01, 0.01, 0.01}, {1.0, 0.0, 0.0, 0.0}, 0.01, 0.008};
    size_t s_prop = 0, s_fix = 0;
    for (int k = 1; k <= 50; k++) {
        stack_probe(0);
        check(nq_horizon_propagate(h, &imu), "horizon propagate");
        size_t s = stack_probe(1);
        s_prop = s > s_prop ? s : s_prop;
        if (k % 5 == 0) {
            stack_probe(0);
            check(nq_horizon_update_pose(h, &f), "horizon pose");
            s = stack_probe(1);
            s_fix = s > s_fix ? s : s_fix;
        }
    }
    stack_probe(0);
    check(nq_horizon_reset(h, &init), "horizon reset");
    size_t s_reset = stack_probe(1);
    printf("\n| horizon filter | context, B | init stack, B | IMU sample stack, B | mocap frame "
           "(queued) stack, B | reset stack, B |\n| --- | ---: | ---: | ---: | ---: | ---: |\n");
    printf("| capacity %d | %zu (bound %d) | %zu | %zu | %zu | %zu |\n", NQ_HORIZON_CAPACITY, size,
           NQ_HORIZON_CONTEXT_MAX, s_init, s_prop, s_fix, s_reset);
    free(mem);
}

static void sizes(void) {
    /* The stacks step through the observations the flight below records (deterministic). */
    NqParams p;
    NqControllerConfig c;
    record("circle_wind_real", CIRCLE_REAL_SET, 1, NQ_CONTROLLER_KIND_NEURAL_SMC_VEHICLE, &p, &c);
    printf("The controller context is **%zu B, align %zu** for any kind (the bound "
           "`NQ_CONTROLLER_CONTEXT_MAX` is %d B).\n\n",
           nq_controller_size(), nq_controller_align(), NQ_CONTROLLER_CONTEXT_MAX);
    printf("A step's stack is the deepest of %d steps of `circle_wind_real`.\n\n", STACK_STEPS);
    printf("| controller kind | believed actuators | init stack, B | step stack, B | "
           "reset stack, B |\n| --- | --- | ---: | ---: | ---: |\n");
    stack_of_controller(NQ_CONTROLLER_KIND_NEURAL_SMC, 0);
    stack_of_controller(NQ_CONTROLLER_KIND_SE3, 0);
    stack_of_controller(NQ_CONTROLLER_KIND_SE3_TUNED, 0);
    stack_of_controller(NQ_CONTROLLER_KIND_SE3_TUNED, 1);
    stack_of_controller(NQ_CONTROLLER_KIND_NEURAL_SMC_VEHICLE, 0);
    stack_of_controller(NQ_CONTROLLER_KIND_NEURAL_SMC_VEHICLE, 1);
    printf("\n| estimator `history` | context, B | init stack, B | propagate stack, B | "
           "position update stack, B |\n| ---: | ---: | ---: | ---: | ---: |\n");
    stack_of_estimator(NQ_ESTIMATOR_HISTORY_SMALL, NQ_ESTIMATOR_SMALL_CONTEXT_MAX);
    stack_of_estimator(NQ_ESTIMATOR_HISTORY_DEFAULT, NQ_ESTIMATOR_DEFAULT_CONTEXT_MAX);
    stack_of_horizon();
}

static void times(void) {
    printf("The best of %d replays of %d steps through the ABI from C.\n\n", REPEAT, STEPS);
    printf("| controller kind | observations replayed | step from C, ns |\n"
           "| --- | --- | ---: |\n");
    time_steps(NQ_CONTROLLER_KIND_NEURAL_SMC, 0);
    time_steps(NQ_CONTROLLER_KIND_SE3, 0);
    time_steps(NQ_CONTROLLER_KIND_SE3_TUNED, 0);
    time_steps(NQ_CONTROLLER_KIND_NEURAL_SMC_VEHICLE, 0);
    time_steps(NQ_CONTROLLER_KIND_SE3_TUNED, 1);
    time_steps(NQ_CONTROLLER_KIND_NEURAL_SMC_VEHICLE, 1);
}

int main(int argc, char **argv) {
    if (argc == 2 && strcmp(argv[1], "sizes") == 0) {
        sizes();
    } else if (argc == 2 && strcmp(argv[1], "times") == 0) {
        times();
    } else {
        fprintf(stderr, "usage: %s sizes|times\n", argc > 0 ? argv[0] : "measure");
        return 2;
    }
    return 0;
}
