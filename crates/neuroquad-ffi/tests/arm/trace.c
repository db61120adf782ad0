/*
 * trace.c: the flight build of the ABI stepped on fixed synthetic inputs, every result printed
 * as the hexadecimal bits of its f64, for comparison between two builds of the same
 * arithmetic: the Cortex-M4F build (thumbv7em-none-eabihf, run in QEMU's mps2-an386 with
 * semihosting) and the host's no_std build. Both compute in IEEE 754 binary64 (software on the
 * M4F, whose FPU is single precision), so the `R` lines must agree bit for bit.
 *
 * Every controller kind is initialised, stepped 200 times along a slow climbing, turning
 * reference from a state near it (the altitude closed through a point mass), reset and stepped
 * again; bad input must come back as its status; the estimator propagates IMU samples and
 * fuses position and attitude fixes, and the delayed-horizon filter takes the same samples,
 * the same position fixes and a mocap frame where the estimator takes an attitude fix. `M` lines are not compared: the context sizes (they
 * differ with the pointer width) and, on ARM, instructions (QEMU's `-icount shift=0` makes one
 * instruction one nanosecond of virtual time, read with the SysTick at the 25 MHz system
 * clock) and the stack each call needs (painted below the caller's stack pointer).
 *
 * Built and run by crates/neuroquad-ffi/tests/arm/run.sh.
 */
#include "neuroquad.h"

#include <stdio.h>
#include <string.h>

#define STEPS 200

static _Alignas(NQ_CONTROLLER_CONTEXT_ALIGN) unsigned char mem[NQ_CONTROLLER_CONTEXT_MAX];
static _Alignas(NQ_ESTIMATOR_CONTEXT_ALIGN) unsigned char est_mem[NQ_ESTIMATOR_SMALL_CONTEXT_MAX];
static _Alignas(NQ_HORIZON_CONTEXT_ALIGN) unsigned char hor_mem[NQ_HORIZON_CONTEXT_MAX];

#if defined(__arm__)
/* SysTick: 24-bit down-counter at the processor clock (QEMU's mps2 system clock, 25 MHz). */
#define SYST_CSR (*(volatile uint32_t *)0xE000E010u)
#define SYST_RVR (*(volatile uint32_t *)0xE000E014u)
#define SYST_CVR (*(volatile uint32_t *)0xE000E018u)
#define NS_PER_TICK 40u /* 1 / 25 MHz; with -icount shift=0 one instruction is 1 ns */

static void ticks_start(void) {
    SYST_RVR = 0x00FFFFFFu;
    SYST_CVR = 0u;
    SYST_CSR = 5u; /* enabled, processor clock, no interrupt */
}
static uint32_t ticks_now(void) { return SYST_CVR; }
static uint32_t instructions_since(uint32_t start) {
    return ((start - SYST_CVR) & 0x00FFFFFFu) * NS_PER_TICK;
}

/* Stack painting: the words in [sp - PAINT, sp - GUARD) are filled with a pattern; the lowest
 * word changed afterwards is the depth the call reached. GUARD keeps paint()'s own frame
 * unpainted. */
#define PAINT_BYTES (112u * 1024u)
#define GUARD_BYTES 256u
#define PATTERN 0xC5A5C5A5u
static uintptr_t painted_sp;

static inline uintptr_t current_sp(void) {
    uintptr_t sp;
    __asm__ volatile("mov %0, sp" : "=r"(sp));
    return sp;
}
__attribute__((noinline)) static void paint(uintptr_t sp) {
    painted_sp = sp;
    for (volatile uint32_t *w = (volatile uint32_t *)(sp - PAINT_BYTES);
         w < (volatile uint32_t *)(sp - GUARD_BYTES); w++) {
        *w = PATTERN;
    }
}
__attribute__((noinline)) static unsigned stack_used(void) {
    volatile uint32_t *w = (volatile uint32_t *)(painted_sp - PAINT_BYTES);
    while (w < (volatile uint32_t *)(painted_sp - GUARD_BYTES) && *w == PATTERN) {
        w++;
    }
    return (unsigned)(painted_sp - (uintptr_t)w);
}
#define PAINT() paint(current_sp())
#define ON_ARM 1
#else
/* The host's precompiled `core` refers to the unwinder's personality routine even in a
 * panic = "abort" build; nothing here unwinds (see nostd_smoke.c). */
void rust_eh_personality(void);
void rust_eh_personality(void) {}
static void ticks_start(void) {}
static uint32_t ticks_now(void) { return 0; }
static uint32_t instructions_since(uint32_t start) { return start; }
#define PAINT() ((void)0)
static unsigned stack_used(void) { return 0; }
#define ON_ARM 0
#endif

/* FNV-1a over the bits of the doubles a run produces. */
static uint64_t fnv = 0xcbf29ce484222325u;
static uint64_t bits(double v) {
    uint64_t b;
    memcpy(&b, &v, sizeof b);
    return b;
}
static void mix(double v) {
    uint64_t b = bits(v);
    for (int i = 0; i < 8; i++) {
        fnv ^= (b >> (8 * i)) & 0xffu;
        fnv *= 0x100000001b3u;
    }
}
static void mix_command(const NqCommand *c) {
    for (int i = 0; i < 4; i++) {
        mix(c->thrusts.thrust[i]);
    }
    mix(c->requested.roll);
    mix(c->requested.pitch);
    mix(c->requested.yaw);
    mix(c->requested.thrust);
    mix(c->allocated.roll);
    mix(c->allocated.pitch);
    mix(c->allocated.yaw);
    mix(c->allocated.thrust);
    mix((double)c->saturated);
}
/* `%016llx` is not in every newlib's strict C11 headers: two 32-bit halves instead. */
static void print_hex(uint64_t b) {
    printf(" %08lx%08lx", (unsigned long)(b >> 32), (unsigned long)(b & 0xffffffffu));
}
static void print_doubles(const char *what, const double *v, int n) {
    printf("R %s", what);
    for (int i = 0; i < n; i++) {
        print_hex(bits(v[i]));
    }
    printf("\n");
}

/* The reference window at step k: a slow climb and drift with a turning heading. Only exact
 * products and sums of short binary fractions, so the C side's arithmetic is trivially the same. */
static void window(NqRefWindow *w, int k) {
    memset(w, 0, sizeof *w);
    for (int i = 0; i < 3; i++) {
        double t = 0.002 * (double)(k + i);
        w->points[i].pos[0] = 0.25 * t;
        w->points[i].pos[1] = -0.125 * t;
        w->points[i].pos[2] = 1.0 + 0.0625 * t;
        w->points[i].vel[0] = 0.25;
        w->points[i].vel[1] = -0.125;
        w->points[i].vel[2] = 0.0625;
        w->points[i].yaw = 0.5 * t;
        w->points[i].yaw_rate = 0.5;
    }
}
/* The vertical motion the commands cause: a point mass under the collective thrust and
 * gravity, so the loop closes in altitude (IEEE basic operations only: the same bits on both
 * builds). */
typedef struct {
    double z, w;
} Vertical;
static void vertical_step(Vertical *v, const NqParams *p, const NqThrusts *t) {
    double total = t->thrust[0] + t->thrust[1] + t->thrust[2] + t->thrust[3];
    v->w += (total / p->mass - p->gravity) * p->ts;
    v->z += v->w * p->ts;
}
/* The state near the reference: a small, slow triangle wave off it in attitude and position,
 * the yaw turning with the reference's, the altitude from the vertical motion. */
static void state(NqState *x, int k, const Vertical *v) {
    int m = k % 40;
    double s = 0.0005 * (double)((m < 20 ? m : 40 - m) - 10);
    double t = 0.002 * (double)k;
    memset(x, 0, sizeof *x);
    x->phi = 0.01 + s;
    x->theta = -0.005 - s;
    x->psi = 0.5 * t + 0.25 * s;
    x->p = 0.1 * s;
    x->q = -0.1 * s;
    x->r = 0.5;
    x->x = 0.25 * t + 0.01 + s;
    x->y = -0.125 * t - 0.01;
    x->z = v->z;
    x->u = 0.25 + s;
    x->v = -0.125;
    x->w = v->w;
}

static int failures = 0;
static void status_line(const char *what, NqStatus got, NqStatus want) {
    printf("R status %s %d\n", what, (int)got);
    if (got != want) {
        printf("FAILED: %s: got %d (%s), want %d\n", what, (int)got, nq_status_str(got), (int)want);
        failures++;
    }
}

static void controllers(void) {
    NqParams p;
    status_line("params_default", nq_params_default(&p), NQ_STATUS_OK);
    /* Sizes differ with the pointer width: an `M` line, not compared. */
    printf("M controller_size %u\n", (unsigned)nq_controller_size());
    NqController *ctx = (NqController *)mem;
    for (uint32_t kind = 0; kind < nq_controller_kind_count(); kind++) {
        const char *name = nq_controller_kind_name(kind);
        NqControllerConfig c;
        status_line("config_default", nq_controller_config_default(kind, &c), NQ_STATUS_OK);

        PAINT();
        uint32_t t0 = ticks_now();
        NqStatus st = nq_controller_init(mem, sizeof mem, kind, &p, &c);
        uint32_t init_instr = instructions_since(t0);
        unsigned init_stack = stack_used();
        status_line("init", st, NQ_STATUS_OK);

        double hover = 0.25 * p.mass * p.gravity;
        NqThrusts applied = {{hover, hover, hover, hover}};
        Vertical vert = {0.99, 0.0};
        NqCommand cmd;
        NqState x;
        NqRefWindow w;
        fnv = 0xcbf29ce484222325u;
        unsigned step_stack = 0;
        uint32_t step_instr = 0, step_max = 0;
        for (int k = 0; k < STEPS; k++) {
            state(&x, k, &vert);
            window(&w, k);
            PAINT();
            uint32_t s0 = ticks_now();
            st = nq_controller_step(ctx, &x, &w, &applied, &cmd);
            uint32_t used = instructions_since(s0);
            step_instr += used;
            step_max = used > step_max ? used : step_max;
            step_stack = stack_used() > step_stack ? stack_used() : step_stack;
            if (st != NQ_STATUS_OK) {
                status_line("step", st, NQ_STATUS_OK);
                break;
            }
            mix_command(&cmd);
            applied = cmd.thrusts;
            vertical_step(&vert, &p, &applied);
        }
        double tel[NQ_MAX_SIGNALS];
        uint32_t n = nq_controller_signal_count(ctx);
        status_line("telemetry", nq_controller_telemetry(ctx, tel, n), NQ_STATUS_OK);
        for (uint32_t i = 0; i < n; i++) {
            mix(tel[i]);
        }
        printf("R %s steps %d signals %u hash", name, STEPS, (unsigned)n);
        print_hex(fnv);
        printf("\n");
        print_doubles("last_thrusts", cmd.thrusts.thrust, 4);

        PAINT();
        t0 = ticks_now();
        st = nq_controller_reset(ctx);
        uint32_t reset_instr = instructions_since(t0);
        unsigned reset_stack = stack_used();
        status_line("reset", st, NQ_STATUS_OK);
        state(&x, 3, &vert);
        window(&w, 3);
        status_line("step_after_reset", nq_controller_step(ctx, &x, &w, &applied, &cmd),
                    NQ_STATUS_OK);
        print_doubles("after_reset", cmd.thrusts.thrust, 4);

        /* Bad input, refused with its status. */
        NqState bad = x;
        bad.r = 0.0 / 0.0;
        status_line("nan_state", nq_controller_step(ctx, &bad, &w, &applied, &cmd),
                    NQ_STATUS_NON_FINITE_STATE);
        bad = x;
        bad.theta = 1.5707963267948966;
        status_line("singular", nq_controller_step(ctx, &bad, &w, &applied, &cmd),
                    NQ_STATUS_SINGULAR_ATTITUDE);
        status_line("null_window", nq_controller_step(ctx, &x, NULL, &applied, &cmd),
                    NQ_STATUS_NULL_POINTER);
        status_line("short_telemetry", nq_controller_telemetry(ctx, tel, n - 1),
                    NQ_STATUS_BUFFER_TOO_SMALL);
        if (ON_ARM) {
            printf("M %s init %lu %u step %lu %u reset %lu %u step_max %lu\n", name,
                   (unsigned long)init_instr, init_stack, (unsigned long)(step_instr / STEPS),
                   step_stack, (unsigned long)reset_instr, reset_stack, (unsigned long)step_max);
        }
    }
    uint32_t unknown = nq_controller_kind_count();
    NqControllerConfig c;
    status_line("unknown_kind", nq_controller_config_default(unknown, &c), NQ_STATUS_UNKNOWN_KIND);
    status_line("misaligned", nq_controller_init(mem + 1, sizeof mem - 1, 0, &p, NULL),
                NQ_STATUS_MISALIGNED);
    status_line("short_buffer", nq_controller_init(mem, 16, 0, &p, NULL),
                NQ_STATUS_BUFFER_TOO_SMALL);
}

static void print_state(const char *what, const NqState *s) {
    double v[12] = {s->phi, s->theta, s->psi, s->p, s->q, s->r,
                    s->x,   s->y,     s->z,   s->u, s->v, s->w};
    print_doubles(what, v, 12);
}

/* The IMU sample and the position fix of step k, shared by both filters. */
static NqImuSample imu_at(int k) {
    double s = 0.0078125 * (double)(k % 13) - 0.046875;
    NqImuSample imu = {{0.01 + 0.5 * s, -0.02, 0.03 - s}, {0.25 * s, -0.125, 9.8125 + s}, 0.002};
    return imu;
}
static NqPositionMeasurement fix_at(int k) {
    double s = 0.0078125 * (double)(k % 13) - 0.046875;
    NqPositionMeasurement m = {{0.001 * s, -0.002, 1.0 + 0.5 * s}, {0.05, 0.05, 0.05}, 0.004};
    return m;
}

static void estimator(void) {
    NqEstimatorConfig ec;
    NqEstimatorInit ei;
    memset(&ei, 0, sizeof ei);
    ei.state.z = 1.0;
    ei.state.psi = 0.25;
    status_line("estimator_config", nq_estimator_config_default(&ec), NQ_STATUS_OK);
    ei.std = ec.initial_std;
    printf("M estimator_size %u\n", (unsigned)nq_estimator_size(NQ_ESTIMATOR_HISTORY_SMALL));
    PAINT();
    uint32_t t0 = ticks_now();
    NqStatus st = nq_estimator_init(est_mem, sizeof est_mem, NQ_ESTIMATOR_HISTORY_SMALL, &ec, &ei);
    uint32_t init_instr = instructions_since(t0);
    unsigned init_stack = stack_used();
    status_line("estimator_init", st, NQ_STATUS_OK);
    NqEstimator *e = (NqEstimator *)est_mem;

    uint32_t prop_instr = 0, fix_instr = 0, att_instr = 0;
    unsigned prop_stack = 0, fix_stack = 0, att_stack = 0;
    int props = 0, fixes = 0, atts = 0;
    NqUpdateReport rep;
    for (int k = 0; k < 400; k++) {
        NqImuSample imu = imu_at(k);
        PAINT();
        t0 = ticks_now();
        st = nq_estimator_propagate(e, &imu);
        prop_instr += instructions_since(t0);
        props++;
        prop_stack = stack_used() > prop_stack ? stack_used() : prop_stack;
        if (st != NQ_STATUS_OK) {
            status_line("propagate", st, NQ_STATUS_OK);
            break;
        }
        if (k % 10 == 9) {
            NqPositionMeasurement m = fix_at(k);
            PAINT();
            t0 = ticks_now();
            st = nq_estimator_update_position(e, &m, &rep);
            fix_instr += instructions_since(t0);
            fix_stack = stack_used() > fix_stack ? stack_used() : fix_stack;
            fixes++;
            printf("R position_fix %d status %d replayed %u nis", k, (int)st, (unsigned)rep.replayed);
            print_hex(bits(rep.nis));
            printf("\n");
        }
        if (k % 50 == 49) {
            NqAttitudeMeasurement a = {{0.9921976672293290, 0.0, 0.0, 0.1246747333852277}, 0.02,
                                       0.0};
            PAINT();
            t0 = ticks_now();
            st = nq_estimator_update_attitude(e, &a, &rep);
            att_instr += instructions_since(t0);
            att_stack = stack_used() > att_stack ? stack_used() : att_stack;
            atts++;
            printf("R attitude_fix %d status %d replayed %u nis", k, (int)st, (unsigned)rep.replayed);
            print_hex(bits(rep.nis));
            printf("\n");
        }
    }
    NqState est;
    status_line("estimator_state", nq_estimator_state(e, &est), NQ_STATUS_OK);
    print_state("estimate", &est);
    NqEstimatorStd sd;
    status_line("estimator_std", nq_estimator_std(e, &sd), NQ_STATUS_OK);
    {
        double v[sizeof sd / sizeof(double)];
        memcpy(v, &sd, sizeof v);
        print_doubles("estimate_std", v, (int)(sizeof v / sizeof v[0]));
    }
    /* Bad input, refused with its status. */
    NqImuSample bad_imu = {{0.0, 0.0, 0.0}, {0.0, 0.0, 9.8125}, 0.0};
    status_line("imu_dt_zero", nq_estimator_propagate(e, &bad_imu), NQ_STATUS_BAD_INTERVAL);
    NqPositionMeasurement bad_std = {{0.0, 0.0, 1.0}, {0.0, 0.05, 0.05}, 0.0};
    status_line("fix_std_zero", nq_estimator_update_position(e, &bad_std, &rep),
                NQ_STATUS_INVALID_INPUT);
    NqPositionMeasurement old = {{0.0, 0.0, 1.0}, {0.05, 0.05, 0.05}, 10.0};
    status_line("fix_too_old", nq_estimator_update_position(e, &old, &rep), NQ_STATUS_TOO_OLD);
    NqPositionMeasurement nan_fix = {{0.0 / 0.0, 0.0, 1.0}, {0.05, 0.05, 0.05}, 0.0};
    status_line("fix_nan", nq_estimator_update_position(e, &nan_fix, &rep),
                NQ_STATUS_NON_FINITE_INPUT);
    status_line("estimator_null", nq_estimator_propagate(NULL, &bad_imu), NQ_STATUS_NULL_POINTER);
    if (ON_ARM) {
        printf("M estimator_run %lu\n", (unsigned long)(prop_instr + fix_instr + att_instr));
        printf("M estimator init %lu %u propagate %lu %u position_fix %lu %u attitude_fix %lu %u\n",
               (unsigned long)init_instr, init_stack, (unsigned long)(prop_instr / (uint32_t)props),
               prop_stack, (unsigned long)(fix_instr / (uint32_t)(fixes ? fixes : 1)), fix_stack,
               (unsigned long)(att_instr / (uint32_t)(atts ? atts : 1)), att_stack);
    }
}

/* The delayed-horizon filter on the estimator's input (its defaults: fusion at 100 Hz, the
 * horizon 20 ms behind): an IMU sample accumulates, one in five closes a fusion interval, and
 * the sample at which the horizon reaches an interval propagates the covariance and fuses the
 * fixes queued in it. */
static void horizon(void) {
    NqHorizonConfig hc;
    NqEstimatorInit ei;
    memset(&ei, 0, sizeof ei);
    ei.state.z = 1.0;
    ei.state.psi = 0.25;
    status_line("horizon_config", nq_horizon_config_default(&hc), NQ_STATUS_OK);
    ei.std = hc.filter.initial_std;
    printf("M horizon_size %u\n", (unsigned)nq_horizon_size());
    PAINT();
    uint32_t t0 = ticks_now();
    NqStatus st = nq_horizon_init(hor_mem, sizeof hor_mem, &hc, &ei);
    uint32_t init_instr = instructions_since(t0);
    unsigned init_stack = stack_used();
    status_line("horizon_init", st, NQ_STATUS_OK);
    NqHorizon *h = (NqHorizon *)hor_mem;

    uint32_t prop_instr = 0, prop_max = 0, fix_instr = 0, pose_instr = 0, consume_instr = 0;
    int consumes = 0;
    double th0 = 0.0, th1 = 0.0;
    unsigned prop_stack = 0, fix_stack = 0, pose_stack = 0;
    int props = 0, fixes = 0, poses = 0;
    for (int k = 0; k < 400; k++) {
        NqImuSample imu = imu_at(k);
        nq_horizon_horizon_time(h, &th0);
        PAINT();
        t0 = ticks_now();
        st = nq_horizon_propagate(h, &imu);
        uint32_t n = instructions_since(t0);
        prop_instr += n;
        prop_max = n > prop_max ? n : prop_max;
        /* The samples at which the horizon moves (it consumes a fusion interval: a covariance
         * propagation and the fixes queued in it) and the rest (an accumulation, and every
         * fusion period the closing of an interval). */
        nq_horizon_horizon_time(h, &th1);
        if (th1 != th0) {
            consume_instr += n;
            consumes++;
        }
        props++;
        prop_stack = stack_used() > prop_stack ? stack_used() : prop_stack;
        if (st != NQ_STATUS_OK) {
            status_line("horizon_propagate", st, NQ_STATUS_OK);
            break;
        }
        if (k % 10 == 9) {
            NqPositionMeasurement m = fix_at(k);
            PAINT();
            t0 = ticks_now();
            st = nq_horizon_update_position(h, &m);
            fix_instr += instructions_since(t0);
            fix_stack = stack_used() > fix_stack ? stack_used() : fix_stack;
            fixes++;
            status_line("horizon_position_fix", st, NQ_STATUS_OK);
        }
        if (k % 50 == 49) {
            NqPoseMeasurement a = {{0.0, -0.002, 1.0}, {0.05, 0.05, 0.05},
                                   {0.9921976672293290, 0.0, 0.0, 0.1246747333852277}, 0.02, 0.0};
            PAINT();
            t0 = ticks_now();
            st = nq_horizon_update_pose(h, &a);
            pose_instr += instructions_since(t0);
            pose_stack = stack_used() > pose_stack ? stack_used() : pose_stack;
            poses++;
            status_line("horizon_pose_fix", st, NQ_STATUS_OK);
        }
        if (k % 50 == 0) {
            NqState x;
            status_line("horizon_state", nq_horizon_state(h, &x), NQ_STATUS_OK);
            char what[32];
            snprintf(what, sizeof what, "horizon_state %d", k);
            print_state(what, &x);
        }
    }
    NqState est;
    status_line("horizon_state", nq_horizon_state(h, &est), NQ_STATUS_OK);
    print_state("horizon_estimate", &est);
    NqEstimatorStd sd;
    status_line("horizon_std", nq_horizon_std(h, &sd), NQ_STATUS_OK);
    {
        double v[sizeof sd / sizeof(double)];
        memcpy(v, &sd, sizeof v);
        print_doubles("horizon_std", v, (int)(sizeof v / sizeof v[0]));
    }
    double times[2];
    status_line("horizon_time", nq_horizon_time(h, &times[0]), NQ_STATUS_OK);
    status_line("horizon_horizon_time", nq_horizon_horizon_time(h, &times[1]), NQ_STATUS_OK);
    print_doubles("horizon_times", times, 2);
    NqHorizonFixes fx;
    status_line("horizon_fixes", nq_horizon_fixes(h, &fx), NQ_STATUS_OK);
    printf("R horizon_fixes fused %u rejected %u\n", (unsigned)fx.fused, (unsigned)fx.rejected);
    /* Bad input, refused with its status. */
    NqImuSample bad_imu = {{0.0, 0.0, 0.0}, {0.0, 0.0, 9.8125}, 0.0};
    status_line("horizon_dt_zero", nq_horizon_propagate(h, &bad_imu), NQ_STATUS_BAD_INTERVAL);
    NqPositionMeasurement old = {{0.0, 0.0, 1.0}, {0.05, 0.05, 0.05}, 0.05};
    status_line("horizon_too_old", nq_horizon_update_position(h, &old), NQ_STATUS_TOO_OLD);
    NqPositionMeasurement nan_fix = {{0.0 / 0.0, 0.0, 1.0}, {0.05, 0.05, 0.05}, 0.0};
    status_line("horizon_fix_nan", nq_horizon_update_position(h, &nan_fix),
                NQ_STATUS_NON_FINITE_INPUT);
    status_line("horizon_not_estimator", nq_horizon_propagate((NqHorizon *)est_mem, &bad_imu),
                NQ_STATUS_NOT_INITIALISED);
    PAINT();
    t0 = ticks_now();
    st = nq_horizon_reset(h, &ei);
    uint32_t reset_instr = instructions_since(t0);
    unsigned reset_stack = stack_used();
    status_line("horizon_reset", st, NQ_STATUS_OK);
    if (ON_ARM) {
        printf("M horizon_run %lu\n", (unsigned long)(prop_instr + fix_instr + pose_instr));
        printf("M horizon_samples accumulate %lu consume %lu of %d\n",
               (unsigned long)((prop_instr - consume_instr) / (uint32_t)(props - consumes)),
               (unsigned long)(consume_instr / (uint32_t)(consumes ? consumes : 1)), consumes);
        printf("M horizon init %lu %u propagate %lu %lu %u position_fix %lu %u pose_fix %lu %u "
               "reset %lu %u\n",
               (unsigned long)init_instr, init_stack, (unsigned long)(prop_instr / (uint32_t)props),
               (unsigned long)prop_max, prop_stack,
               (unsigned long)(fix_instr / (uint32_t)(fixes ? fixes : 1)), fix_stack,
               (unsigned long)(pose_instr / (uint32_t)(poses ? poses : 1)), pose_stack,
               (unsigned long)reset_instr, reset_stack);
    }
}

/* The instruction count checked against a loop of known length: 3 + 2 n instructions. */
static void calibrate(void) {
#if defined(__arm__)
    uint32_t n = 100000u;
    uint32_t t0 = ticks_now();
    __asm__ volatile("1:\n\tsubs %0, %0, #1\n\tbne 1b" : "+r"(n) : : "cc");
    uint32_t counted = instructions_since(t0);
    printf("M calibration %lu %lu\n", 3ul + 2ul * 100000ul, (unsigned long)counted);
#endif
}

int main(void) {
    ticks_start();
    calibrate();
    controllers();
    estimator();
    horizon();
    printf("DONE %d failure(s)\n", failures);
    return failures ? 1 : 0;
}
