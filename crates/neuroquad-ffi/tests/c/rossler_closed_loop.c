/*
 * rossler_closed_loop.c: the paper's first experiment (`rossler`, 1600 s, 80 000 steps) flown
 * closed loop entirely through the C ABI: the simulator through nq_sim_*, `neural-smc`
 * through nq_controller_* in a static buffer. Each step's row (the 22 documented columns of
 * timeseries.csv, `saturated`, the thrust chain `ctrl_T1..4` (requested) and `cmd_T1..4`
 * (what reached the motors), the state the controller received `est_*`, and the controller's
 * telemetry, named by nq_controller_signal) is written to OUT.csv; with REFERENCE.csv (a
 * `neuroquad run rossler --no-figures` timeseries.csv, whose other columns are ignored) each
 * column is found by its name and every number is compared bit for bit with the Rust run's;
 * the program fails at the first difference.
 *
 *   rossler_closed_loop OUT.csv [REFERENCE.csv]
 *
 * Built and run by .ci/run against the staticlib (default feature `sim`):
 *   cc -std=c11 -Wall -Wextra -Werror -pedantic -DNQ_FEATURE_SIM -Icrates/neuroquad-ffi/include \
 *      crates/neuroquad-ffi/tests/c/rossler_closed_loop.c target/debug/libneuroquad_ffi.a \
 *      -lpthread -ldl -lm -o target/c/rossler_closed_loop
 */
#include "neuroquad.h"

#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define DOCUMENTED 22
#define CHAIN 20
#define MAX_COLUMNS (DOCUMENTED + 1 + CHAIN + NQ_MAX_SIGNALS)
#define MAX_LINE 65536

static const char *const DOC_NAMES[DOCUMENTED] = {
    "t", "phi", "theta", "psi", "p", "q", "r", "x", "y", "z", "u", "v", "w",
    "x_ref", "y_ref", "z_ref", "psi_ref", "T1", "T2", "T3", "T4", "mass",
};

/* After `saturated`: the thrusts requested and commanded (the actuator chain), and the
 * state the controller received (its estimator's output: the truth on rossler). */
static const char *const CHAIN_NAMES[CHAIN] = {
    "ctrl_T1", "ctrl_T2", "ctrl_T3", "ctrl_T4", "cmd_T1", "cmd_T2", "cmd_T3",
    "cmd_T4",  "est_phi", "est_theta", "est_psi", "est_p", "est_q", "est_r",
    "est_x",   "est_y",   "est_z",   "est_u",   "est_v", "est_w",
};

static _Alignas(NQ_CONTROLLER_CONTEXT_ALIGN) unsigned char controller_mem[NQ_CONTROLLER_CONTEXT_MAX];

static void check(NqStatus s, const char *what) {
    if (s != NQ_STATUS_OK) {
        fprintf(stderr, "%s: status %d (%s)\n", what, (int)s, nq_status_str(s));
        exit(1);
    }
}

/* Split a CSV line in place; returns the number of fields. */
static size_t split(char *line, char **fields, size_t max) {
    size_t n = 0;
    char *p = line;
    line[strcspn(line, "\r\n")] = '\0';
    while (n < max) {
        fields[n++] = p;
        char *c = strchr(p, ',');
        if (!c) {
            break;
        }
        *c = '\0';
        p = c + 1;
    }
    return n;
}

/* FNV-1a over the bits of the doubles (a fingerprint for the log). */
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
    if (argc < 2 || argc > 3) {
        fprintf(stderr, "usage: %s OUT.csv [REFERENCE.csv]\n", argv[0]);
        return 2;
    }
    if (nq_abi_version() != NQ_ABI_VERSION) {
        fprintf(stderr, "library ABI %u, header %u\n", (unsigned)nq_abi_version(), NQ_ABI_VERSION);
        return 1;
    }

    char err[512];
    NqSim *sim = NULL;
    if (nq_sim_new(NQ_SCENARIO_SOURCE_BUILTIN, "rossler", NULL, 0, &sim, err, sizeof err) !=
        NQ_STATUS_OK) {
        fprintf(stderr, "nq_sim_new: %s\n", err);
        return 1;
    }
    uint64_t seed = 0, steps = 0;
    uint32_t kind = 0;
    check(nq_sim_seed(sim, &seed), "nq_sim_seed");
    check(nq_sim_steps(sim, &steps), "nq_sim_steps");
    check(nq_sim_controller_kind(sim, &kind), "nq_sim_controller_kind");
    if (kind != NQ_CONTROLLER_KIND_NEURAL_SMC) {
        fprintf(stderr, "rossler should name neural-smc, names %s\n", nq_controller_kind_name(kind));
        return 1;
    }

    /* The controller the Rust run flies: the scenario's tables, weights drawn from its seed. */
    NqParams params;
    NqControllerConfig config;
    check(nq_sim_controller_setup(sim, kind, seed, &params, &config), "nq_sim_controller_setup");
    if (nq_controller_size() > sizeof controller_mem) {
        fprintf(stderr, "context of %zu bytes does not fit\n", nq_controller_size());
        return 1;
    }
    check(nq_controller_init(controller_mem, sizeof controller_mem, kind, &params, &config),
          "nq_controller_init");
    NqController *ctx = (NqController *)controller_mem;

    uint32_t n_signals = nq_controller_signal_count(ctx);
    const char *names[MAX_COLUMNS];
    size_t n_cols = 0;
    for (size_t i = 0; i < DOCUMENTED; i++) {
        names[n_cols++] = DOC_NAMES[i];
    }
    names[n_cols++] = "saturated";
    for (size_t i = 0; i < CHAIN; i++) {
        names[n_cols++] = CHAIN_NAMES[i];
    }
    for (uint32_t i = 0; i < n_signals; i++) {
        NqSignal s;
        check(nq_controller_signal(ctx, i, &s), "nq_controller_signal");
        names[n_cols++] = s.name;
    }

    FILE *out = fopen(argv[1], "w");
    if (!out) {
        perror(argv[1]);
        return 1;
    }
    for (size_t i = 0; i < n_cols; i++) {
        fprintf(out, "%s%s", i ? "," : "", names[i]);
    }
    fputc('\n', out);

    /* The reference file, its columns mapped by name onto ours. */
    FILE *ref = NULL;
    size_t ref_index[MAX_COLUMNS];
    char *line = malloc(MAX_LINE);
    char *fields[512];
    if (!line) {
        return 1;
    }
    if (argc == 3) {
        ref = fopen(argv[2], "r");
        if (!ref || !fgets(line, MAX_LINE, ref)) {
            perror(argv[2]);
            return 1;
        }
        size_t nf = split(line, fields, 512);
        for (size_t c = 0; c < n_cols; c++) {
            size_t j = 0;
            while (j < nf && strcmp(fields[j], names[c]) != 0) {
                j++;
            }
            if (j == nf) {
                fprintf(stderr, "%s has no column `%s`\n", argv[2], names[c]);
                return 1;
            }
            ref_index[c] = j;
        }
    }

    NqObservation obs;
    NqCommand cmd;
    NqState predicted;
    NqTransition tr;
    double row[MAX_COLUMNS], tel[NQ_MAX_SIGNALS];
    uint64_t rows = 0, hash = 0xcbf29ce484222325ULL;
    for (;;) {
        check(nq_sim_observe(sim, &obs), "nq_sim_observe");
        if (obs.status != NQ_SIM_STATUS_RUNNING) {
            break;
        }
        check(nq_controller_step(ctx, &obs.state, &obs.reference, &obs.applied, &cmd),
              "nq_controller_step");
        int has_prediction = nq_controller_predicted_next(ctx, &predicted) == NQ_STATUS_OK;
        check(nq_sim_step_command(sim, &cmd, has_prediction ? &predicted : NULL, &tr),
              "nq_sim_step_command");
        check(nq_controller_telemetry(ctx, tel, NQ_MAX_SIGNALS), "nq_controller_telemetry");

        const NqState *x = &tr.state;
        const double doc[DOCUMENTED] = {
            tr.t, x->phi, x->theta, x->psi, x->p, x->q, x->r, x->x, x->y, x->z, x->u, x->v, x->w,
            tr.reference.pos[0], tr.reference.pos[1], tr.reference.pos[2], tr.reference.yaw,
            tr.delivered.thrust[0], tr.delivered.thrust[1], tr.delivered.thrust[2],
            tr.delivered.thrust[3], tr.mass,
        };
        size_t n = 0;
        for (size_t i = 0; i < DOCUMENTED; i++) {
            row[n++] = doc[i];
        }
        row[n++] = tr.saturated;
        const NqState *e = &obs.state;
        const double chain[CHAIN] = {
            tr.requested.thrust[0], tr.requested.thrust[1], tr.requested.thrust[2],
            tr.requested.thrust[3], tr.command.thrust[0],   tr.command.thrust[1],
            tr.command.thrust[2],   tr.command.thrust[3],   e->phi, e->theta, e->psi, e->p, e->q,
            e->r, e->x, e->y, e->z, e->u, e->v, e->w,
        };
        for (size_t i = 0; i < CHAIN; i++) {
            row[n++] = chain[i];
        }
        for (uint32_t i = 0; i < n_signals; i++) {
            row[n++] = tel[i];
        }
        for (size_t i = 0; i < n; i++) {
            fprintf(out, "%s%.17g", i ? "," : "", row[i]);
            hash = fnv(hash, row[i]);
        }
        fputc('\n', out);

        if (ref) {
            if (!fgets(line, MAX_LINE, ref)) {
                fprintf(stderr, "reference ends after %" PRIu64 " rows\n", rows);
                return 1;
            }
            size_t nf = split(line, fields, 512);
            for (size_t c = 0; c < n; c++) {
                if (ref_index[c] >= nf) {
                    fprintf(stderr, "reference row %" PRIu64 " is short\n", rows);
                    return 1;
                }
                double want = strtod(fields[ref_index[c]], NULL);
                if (memcmp(&want, &row[c], sizeof want) != 0) {
                    fprintf(stderr,
                            "row %" PRIu64 " (t = %.17g), column `%s`: C %.17g, Rust %.17g (%s)\n",
                            rows, tr.t, names[c], row[c], want, fields[ref_index[c]]);
                    return 1;
                }
            }
        }
        rows++;
    }
    if (fclose(out) != 0) {
        perror(argv[1]);
        return 1;
    }
    uint32_t status = 0;
    check(nq_sim_status(sim, &status), "nq_sim_status");
    if (status != NQ_SIM_STATUS_COMPLETED || rows != steps) {
        nq_sim_error(sim, err, sizeof err);
        fprintf(stderr, "episode ended after %" PRIu64 " of %" PRIu64 " steps: %s\n", rows, steps,
                err);
        return 1;
    }
    if (ref) {
        if (fgets(line, MAX_LINE, ref)) {
            fprintf(stderr, "reference has more than %" PRIu64 " rows\n", rows);
            return 1;
        }
        fclose(ref);
    }
    printf("rossler through the C ABI: %" PRIu64 " steps, %zu columns, context %zu bytes, "
           "fingerprint %016" PRIx64 "%s\n",
           rows, n_cols, nq_controller_size(), hash,
           ref ? ", bit-identical to the Rust run" : "");
    free(line);
    nq_sim_free(sim);
    return 0;
}
