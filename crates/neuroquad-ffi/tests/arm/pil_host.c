/*
 * pil_host.c: processor in the loop. The simulator runs on the host (nq_sim_*, the staticlib
 * with feature `sim`) and flies a built-in scenario with its controller running inside QEMU's
 * Cortex-M4F (pil_guest.c on the flight staticlib), the two talking over the guest's
 * semihosting stdin/stdout (the protocol is in pil_guest.c). The controller gets what the
 * simulator's own controller gets: the state, the reference window, the last command and the
 * period's measurements (IMU samples, position fix, estimator bias; nq_sim_measurements).
 * The flight staticlib flies the single-precision core; in lock step the same guest program,
 * built for the host against the host's flight staticlib (the same f32 arithmetic), gets the
 * same messages, and every reply of the processor must equal the host's bit for bit: the
 * flight on the processor is the host's flight. The simulator's own controller (this
 * program's staticlib, the f64 core) is stepped on the same inputs too, and the largest thrust
 * difference between the two precisions is printed.
 *
 *   pil_host SCENARIO HOST_GUEST REFERENCE.csv|- QEMU [QEMU ARGS ...]
 *
 * REFERENCE.csv: the timeseries.csv of the simulator's own flight of the scenario with
 * `controller.precision = "f32"` (the simulator's single-precision controller): every step's
 * time, position, attitude and delivered thrusts must equal the processor's flight bit for bit,
 * so the closed loop the simulator measures in f32 is the one flown on the processor's
 * arithmetic. `-` skips it. Prints the steps flown, the fingerprint of the trajectory and the
 * position RMSE over the scored window; exits 1 at the first difference. Built and run by
 * pil.sh.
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
static char reference[MAX_LINE];
static char csv[MAX_LINE];

/* The columns compared with the simulator's f32 flight, in the order of `v` below. */
#define COMPARED 10
static const char *const COLUMNS[COMPARED] = {"x", "y", "z", "phi", "theta", "psi",
                                              "T1", "T2", "T3", "T4"};

/* Split a CSV line in place; returns the number of fields. */
static size_t split(char *text, char **fields, size_t max) {
    size_t n = 0;
    char *p = text;
    while (n < max) {
        fields[n++] = p;
        char *comma = strchr(p, ',');
        if (!comma) {
            break;
        }
        *comma = '\0';
        p = comma + 1;
    }
    return n;
}
static pid_t qemu = -1, host_guest = -1;
static NqImuMeasurement samples[NQ_MAX_IMU_SAMPLES];

static void fail(const char *what) {
    fprintf(stderr, "pil: %s\n", what);
    if (qemu > 0) {
        kill(qemu, SIGKILL);
    }
    if (host_guest > 0) {
        kill(host_guest, SIGKILL);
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

static void read_reply(FILE *from, char *into, const char *who) {
    if (!fgets(into, MAX_LINE, from)) {
        fprintf(stderr, "pil: %s closed its output\n", who);
        fail("a guest stopped");
    }
    into[strcspn(into, "\r\n")] = '\0';
    if (strncmp(into, "ERR", 3) == 0) {
        fprintf(stderr, "pil: %s: %s\n", who, into);
        fail("a guest refused");
    }
}

/* Run argv with its stdin and stdout on two pipes. */
static pid_t spawn(char **argv, FILE **to, FILE **from) {
    int to_child[2], from_child[2];
    if (pipe(to_child) != 0 || pipe(from_child) != 0) {
        fail("pipe");
    }
    pid_t pid = fork();
    if (pid < 0) {
        fail("fork");
    }
    if (pid == 0) {
        dup2(to_child[0], 0);
        dup2(from_child[1], 1);
        close(to_child[1]);
        close(from_child[0]);
        execvp(argv[0], argv);
        perror(argv[0]);
        _exit(127);
    }
    close(to_child[0]);
    close(from_child[1]);
    *to = fdopen(to_child[1], "w");
    *from = fdopen(from_child[0], "r");
    if (!*to || !*from) {
        fail("fdopen");
    }
    return pid;
}

/* What the host sends goes to both guests: the processor and the host's build of it. */
static FILE *to_qemu, *to_host;

static void send(const char *text) {
    fputs(text, to_qemu);
    fputs(text, to_host);
}

static void send_hex(const void *src, size_t n) {
    hex(to_qemu, src, n);
    hex(to_host, src, n);
}

static void send_flush(void) {
    fflush(to_qemu);
    fflush(to_host);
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
    if (argc < 5) {
        fprintf(stderr, "usage: %s SCENARIO HOST_GUEST REFERENCE.csv|- QEMU [QEMU ARGS ...]\n",
                argv[0]);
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

    FILE *from_qemu = NULL, *from_host = NULL;
    char *host_argv[] = {argv[2], NULL};
    FILE *ref = NULL;
    size_t ref_index[COMPARED];
    char *fields[512];
    if (strcmp(argv[3], "-") != 0) {
        ref = fopen(argv[3], "r");
        if (!ref || !fgets(csv, sizeof csv, ref)) {
            fprintf(stderr, "pil: cannot read the reference %s\n", argv[3]);
            return 2;
        }
        csv[strcspn(csv, "\r\n")] = '\0';
        size_t nf = split(csv, fields, 512);
        for (size_t c = 0; c < COMPARED; c++) {
            ref_index[c] = nf;
            for (size_t f = 0; f < nf; f++) {
                if (strcmp(fields[f], COLUMNS[c]) == 0) {
                    ref_index[c] = f;
                }
            }
            if (ref_index[c] == nf) {
                fprintf(stderr, "pil: the reference has no column `%s`\n", COLUMNS[c]);
                return 2;
            }
        }
    }
    qemu = spawn(argv + 4, &to_qemu, &from_qemu);
    host_guest = spawn(host_argv, &to_host, &from_host);

    char text[64];
    snprintf(text, sizeof text, "INIT %u %u %u ", (unsigned)kind, (unsigned)sizeof params,
             (unsigned)sizeof config);
    send(text);
    send_hex(&params, sizeof params);
    send(" ");
    send_hex(&config, sizeof config);
    send("\n");
    send_flush();
    read_reply(from_qemu, line, "the processor");
    read_reply(from_host, reference, "the host's guest");
    unsigned guest_context = 0, host_context = 0;
    if (sscanf(line, "READY %u", &guest_context) != 1 ||
        sscanf(reference, "READY %u", &host_context) != 1) {
        fprintf(stderr, "pil: the guests said: %s / %s\n", line, reference);
        fail("no READY");
    }

    NqObservation obs;
    NqCommand cmd, mine;
    NqState predicted;
    double max_dt = 0.0;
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
        send("STEP ");
        send_hex(&obs.state, sizeof obs.state);
        send(" ");
        send_hex(&obs.reference, sizeof obs.reference);
        send(" ");
        send_hex(&obs.applied, sizeof obs.applied);
        snprintf(text, sizeof text, " %u", (unsigned)m.imu_len);
        send(text);
        for (uint32_t i = 0; i < m.imu_len; i++) {
            send(" ");
            send_hex(&m.imu[i], sizeof m.imu[i]);
        }
        snprintf(text, sizeof text, " %u ", (unsigned)m.has_fix);
        send(text);
        send_hex(&m.fix, sizeof m.fix);
        snprintf(text, sizeof text, " %u ", (unsigned)m.has_bias);
        send(text);
        send_hex(m.bias_gyro, sizeof m.bias_gyro);
        send(" ");
        send_hex(m.bias_accel, sizeof m.bias_accel);
        send("\n");
        send_flush();

        /* The simulator's own controller (f64 core) on the same inputs, for the comparison. */
        check(nq_controller_step_measured(host, &m, &obs.state, &obs.reference, &obs.applied,
                                          &mine),
              "nq_controller_step_measured (host, f64)");

        read_reply(from_qemu, line, "the processor");
        read_reply(from_host, reference, "the host's guest");
        if (strcmp(line, reference) != 0) {
            fprintf(stderr,
                    "pil: step %" PRIu64 ": the processor's reply differs from the host's build "
                    "of the same arithmetic:\n  processor %.120s\n  host      %.120s\n",
                    rows, line, reference);
            fail("not bit-identical");
        }
        int has = 0, used = 0;
        const char *p = strncmp(line, "CMD ", 4) == 0 ? unhex(line + 4, &cmd, sizeof cmd) : NULL;
        if (!p || sscanf(p, " %d %n", &has, &used) != 1 ||
            !unhex(p + used, &predicted, sizeof predicted)) {
            fprintf(stderr, "pil: step %" PRIu64 ": the processor said: %.80s\n", rows, line);
            fail("a malformed CMD");
        }
        for (int i = 0; i < 4; i++) {
            double d = fabs(cmd.thrusts.thrust[i] - mine.thrusts.thrust[i]);
            if (d > max_dt) {
                max_dt = d;
            }
        }
        check(nq_sim_step_command(sim, &cmd, has ? &predicted : NULL, &tr), "nq_sim_step_command");
        const NqState *x = &tr.state;
        const double v[] = {x->x, x->y, x->z, x->phi, x->theta, x->psi,
                            tr.delivered.thrust[0], tr.delivered.thrust[1],
                            tr.delivered.thrust[2], tr.delivered.thrust[3]};
        for (size_t i = 0; i < sizeof v / sizeof v[0]; i++) {
            hash = fnv(hash, v[i]);
        }
        if (ref) {
            if (!fgets(csv, sizeof csv, ref)) {
                fprintf(stderr, "pil: the reference ends after %" PRIu64 " rows\n", rows);
                fail("the reference is short");
            }
            csv[strcspn(csv, "\r\n")] = '\0';
            size_t nf = split(csv, fields, 512);
            for (size_t c = 0; c < COMPARED; c++) {
                double want = ref_index[c] < nf ? strtod(fields[ref_index[c]], NULL) : NAN;
                if (memcmp(&want, &v[c], sizeof want) != 0) {
                    fprintf(stderr,
                            "pil: step %" PRIu64 " (t = %.17g), `%s`: processor %.17g, the "
                            "simulator's f32 flight %.17g\n",
                            rows, tr.t, COLUMNS[c], v[c], want);
                    fail("the processor's flight is not the simulator's f32 flight");
                }
            }
        }
        if (tr.t >= 10.0) {
            const double e[3] = {x->x - tr.reference.pos[0], x->y - tr.reference.pos[1],
                                 x->z - tr.reference.pos[2]};
            sq += e[0] * e[0] + e[1] * e[1] + e[2] * e[2];
            scored++;
        }
        rows++;
    }
    send("END\n");
    send_flush();
    fclose(to_qemu);
    fclose(to_host);
    int wstatus = 0, hstatus = 0;
    waitpid(qemu, &wstatus, 0);
    qemu = -1;
    waitpid(host_guest, &hstatus, 0);
    host_guest = -1;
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
    if (!WIFEXITED(hstatus) || WEXITSTATUS(hstatus) != 0) {
        fail("the host's guest did not exit cleanly");
    }
    printf("processor in the loop: %s flown by `%s` on the Cortex-M4F (context %u B there), "
           "%" PRIu64 " steps, every command bit-identical to the host's build of the same "
           "arithmetic (context %u B there)%s; position RMSE from t = 10 s %.4f m, fingerprint "
           "%016" PRIx64 "; largest thrust difference from the f64 controller on the same "
           "inputs %.3g N\n",
           argv[1], nq_controller_kind_name(kind), guest_context, rows, host_context,
           ref ? ", the trajectory bit-identical to the simulator's own f32 flight" : "",
           sqrt(sq / (double)(scored ? scored : 1)), hash, max_dt);
    nq_sim_free(sim);
    return 0;
}
