/*
 * pil_host.c: processor in the loop. The simulator runs on the host (nq_sim_*, the staticlib
 * with feature `sim`) and flies a built-in scenario with its controller running inside QEMU's
 * Cortex-M4F (pil_guest.c on the flight staticlib), the two talking over the guest's
 * semihosting stdin/stdout (the protocol is in pil_guest.c). The controller gets what the
 * simulator's own controller gets: the state, the reference window, the last command and the
 * period's measurements (IMU samples, position fix, estimator bias; nq_sim_measurements). In lock step the host flies the
 * same controller itself through the ABI, and every command and prediction of the processor
 * must equal the host's bit for bit: the flight on the processor is the host's flight.
 *
 *   pil_host SCENARIO QEMU [QEMU ARGS ...]
 *
 * Prints the steps flown, the fingerprint of the trajectory and the position RMSE over the
 * scored window; exits 1 at the first difference. Built and run by pil.sh.
 */
#define _POSIX_C_SOURCE 200809L
#include "neuroquad.h"

#include <inttypes.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#define MAX_LINE 16384

static _Alignas(NQ_CONTROLLER_CONTEXT_ALIGN) unsigned char host_mem[NQ_CONTROLLER_CONTEXT_MAX];
static char line[MAX_LINE];
static pid_t qemu = -1;
static NqImuMeasurement samples[NQ_MAX_IMU_SAMPLES];

static void fail(const char *what) {
    fprintf(stderr, "pil: %s\n", what);
    if (qemu > 0) {
        kill(qemu, SIGKILL);
    }
    exit(1);
}

static void check(NqStatus s, const char *what) {
    if (s != NQ_STATUS_OK) {
        fprintf(stderr, "pil: %s: status %d (%s)\n", what, (int)s, nq_status_str(s));
        fail("a host call failed");
    }
}

static void hex(FILE *f, const void *src, size_t n) {
    const unsigned char *s = src;
    static const char digits[] = "0123456789abcdef";
    for (size_t i = 0; i < n; i++) {
        fputc(digits[s[i] >> 4], f);
        fputc(digits[s[i] & 15], f);
    }
}

static int hexval(char c) {
    return c >= '0' && c <= '9' ? c - '0' : c >= 'a' && c <= 'f' ? c - 'a' + 10 : -1;
}

static const char *unhex(const char *p, void *dst, size_t n) {
    unsigned char *d = dst;
    while (*p == ' ') {
        p++;
    }
    for (size_t i = 0; i < n; i++) {
        int hi = hexval(p[2 * i]), lo = hexval(p[2 * i + 1]);
        if (hi < 0 || lo < 0) {
            return NULL;
        }
        d[i] = (unsigned char)(hi * 16 + lo);
    }
    return p + 2 * n;
}

static void read_reply(FILE *from) {
    if (!fgets(line, sizeof line, from)) {
        fail("the processor closed its output");
    }
    line[strcspn(line, "\r\n")] = '\0';
    if (strncmp(line, "ERR", 3) == 0) {
        fprintf(stderr, "pil: the processor: %s\n", line);
        fail("the processor refused");
    }
}

static int same_wrench(const NqWrench *a, const NqWrench *b) {
    return memcmp(a, b, sizeof *a) == 0;
}

static int same_command(const NqCommand *a, const NqCommand *b) {
    return memcmp(&a->thrusts, &b->thrusts, sizeof a->thrusts) == 0 &&
           same_wrench(&a->requested, &b->requested) &&
           same_wrench(&a->allocated, &b->allocated) && a->saturated == b->saturated;
}

static uint64_t fnv(uint64_t h, double v) {
    unsigned char b[sizeof v];
    memcpy(b, &v, sizeof v);
    for (size_t i = 0; i < sizeof v; i++) {
        h ^= b[i];
        h *= 0x100000001b3ULL;
    }
    return h;
}

int main(int argc, char **argv) {
    if (argc < 3) {
        fprintf(stderr, "usage: %s SCENARIO QEMU [QEMU ARGS ...]\n", argv[0]);
        return 2;
    }
    char err[512];
    NqSim *sim = NULL;
    if (nq_sim_new(NQ_SCENARIO_SOURCE_BUILTIN, argv[1], NULL, 0, &sim, err, sizeof err) !=
        NQ_STATUS_OK) {
        fprintf(stderr, "pil: nq_sim_new: %s\n", err);
        return 2;
    }
    uint64_t seed = 0, steps = 0;
    uint32_t kind = 0;
    check(nq_sim_seed(sim, &seed), "nq_sim_seed");
    check(nq_sim_steps(sim, &steps), "nq_sim_steps");
    check(nq_sim_controller_kind(sim, &kind), "nq_sim_controller_kind");
    NqParams params;
    NqControllerConfig config;
    check(nq_sim_controller_setup(sim, kind, seed, &params, &config), "nq_sim_controller_setup");
    check(nq_controller_init(host_mem, sizeof host_mem, kind, &params, &config),
          "nq_controller_init");
    NqController *host = (NqController *)host_mem;

    /* QEMU with its stdin and stdout on two pipes. */
    int to_guest[2], from_guest[2];
    if (pipe(to_guest) != 0 || pipe(from_guest) != 0) {
        fail("pipe");
    }
    qemu = fork();
    if (qemu < 0) {
        fail("fork");
    }
    if (qemu == 0) {
        dup2(to_guest[0], 0);
        dup2(from_guest[1], 1);
        close(to_guest[1]);
        close(from_guest[0]);
        execvp(argv[2], argv + 2);
        perror(argv[2]);
        _exit(127);
    }
    close(to_guest[0]);
    close(from_guest[1]);
    FILE *to = fdopen(to_guest[1], "w");
    FILE *from = fdopen(from_guest[0], "r");
    if (!to || !from) {
        fail("fdopen");
    }

    fprintf(to, "INIT %u %u %u ", (unsigned)kind, (unsigned)sizeof params,
            (unsigned)sizeof config);
    hex(to, &params, sizeof params);
    fputc(' ', to);
    hex(to, &config, sizeof config);
    fputc('\n', to);
    fflush(to);
    read_reply(from);
    unsigned guest_context = 0;
    if (sscanf(line, "READY %u", &guest_context) != 1) {
        fprintf(stderr, "pil: the processor said: %s\n", line);
        fail("no READY");
    }

    NqObservation obs;
    NqCommand cmd, mine;
    NqState predicted, my_predicted;
    NqTransition tr;
    uint64_t rows = 0, hash = 0xcbf29ce484222325ULL;
    double sq = 0.0;
    uint64_t scored = 0;
    for (;;) {
        check(nq_sim_observe(sim, &obs), "nq_sim_observe");
        if (obs.status != NQ_SIM_STATUS_RUNNING) {
            break;
        }
        NqMeasurements m;
        check(nq_sim_measurements(sim, samples, NQ_MAX_IMU_SAMPLES, &m), "nq_sim_measurements");
        fputs("STEP ", to);
        hex(to, &obs.state, sizeof obs.state);
        fputc(' ', to);
        hex(to, &obs.reference, sizeof obs.reference);
        fputc(' ', to);
        hex(to, &obs.applied, sizeof obs.applied);
        fprintf(to, " %u", (unsigned)m.imu_len);
        for (uint32_t i = 0; i < m.imu_len; i++) {
            fputc(' ', to);
            hex(to, &m.imu[i], sizeof m.imu[i]);
        }
        fprintf(to, " %u ", (unsigned)m.has_fix);
        hex(to, &m.fix, sizeof m.fix);
        fprintf(to, " %u ", (unsigned)m.has_bias);
        hex(to, m.bias_gyro, sizeof m.bias_gyro);
        fputc(' ', to);
        hex(to, m.bias_accel, sizeof m.bias_accel);
        fputc('\n', to);
        fflush(to);

        check(nq_controller_step_measured(host, &m, &obs.state, &obs.reference, &obs.applied,
                                          &mine),
              "nq_controller_step_measured (host)");
        memset(&my_predicted, 0, sizeof my_predicted);
        int my_has = nq_controller_predicted_next(host, &my_predicted) == NQ_STATUS_OK;

        read_reply(from);
        int has = 0, used = 0;
        const char *p = strncmp(line, "CMD ", 4) == 0 ? unhex(line + 4, &cmd, sizeof cmd) : NULL;
        if (!p || sscanf(p, " %d %n", &has, &used) != 1 ||
            !unhex(p + used, &predicted, sizeof predicted)) {
            fprintf(stderr, "pil: step %" PRIu64 ": the processor said: %.80s\n", rows, line);
            fail("a malformed CMD");
        }
        if (!same_command(&cmd, &mine) || has != my_has ||
            (has && memcmp(&predicted, &my_predicted, sizeof predicted) != 0)) {
            fprintf(stderr,
                    "pil: step %" PRIu64 ": the processor's command differs from the host's: "
                    "T1 %.17g against %.17g\n",
                    rows, cmd.thrusts.thrust[0], mine.thrusts.thrust[0]);
            fail("not bit-identical");
        }
        check(nq_sim_step_command(sim, &cmd, has ? &predicted : NULL, &tr), "nq_sim_step_command");
        const NqState *x = &tr.state;
        const double v[] = {x->x, x->y, x->z, x->phi, x->theta, x->psi,
                            tr.delivered.thrust[0], tr.delivered.thrust[1],
                            tr.delivered.thrust[2], tr.delivered.thrust[3]};
        for (size_t i = 0; i < sizeof v / sizeof v[0]; i++) {
            hash = fnv(hash, v[i]);
        }
        if (tr.t >= 10.0) {
            const double e[3] = {x->x - tr.reference.pos[0], x->y - tr.reference.pos[1],
                                 x->z - tr.reference.pos[2]};
            sq += e[0] * e[0] + e[1] * e[1] + e[2] * e[2];
            scored++;
        }
        rows++;
    }
    fputs("END\n", to);
    fflush(to);
    fclose(to);
    int wstatus = 0;
    waitpid(qemu, &wstatus, 0);
    qemu = -1;
    uint32_t status = 0;
    check(nq_sim_status(sim, &status), "nq_sim_status");
    if (status != NQ_SIM_STATUS_COMPLETED || rows != steps) {
        nq_sim_error(sim, err, sizeof err);
        fprintf(stderr, "pil: the episode ended after %" PRIu64 " of %" PRIu64 " steps: %s\n",
                rows, steps, err);
        return 1;
    }
    if (!WIFEXITED(wstatus) || WEXITSTATUS(wstatus) != 0) {
        fail("QEMU did not exit cleanly");
    }
    printf("processor in the loop: %s flown by `%s` on the Cortex-M4F (context %u B there), "
           "%" PRIu64 " steps, every command bit-identical to the host's; position RMSE from "
           "t = 10 s %.4f m, fingerprint %016" PRIx64 "\n",
           argv[1], nq_controller_kind_name(kind), guest_context, rows,
           sqrt(sq / (double)(scored ? scored : 1)), hash);
    nq_sim_free(sim);
    return 0;
}
