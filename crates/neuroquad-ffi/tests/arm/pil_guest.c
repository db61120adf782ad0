/*
 * pil_guest.c: the controller side of the processor-in-the-loop flight. It runs bare-metal in
 * QEMU's Cortex-M4F (mps2-an386) against the flight staticlib for thumbv7em-none-eabihf and
 * talks to pil_host.c over semihosting stdin/stdout, one line a message, every number as the
 * hexadecimal of its bytes (exact, and the same on both sides: both are little-endian and lay
 * out the ABI's structs of doubles and integers the same way, which the first message checks):
 *
 *   host  -> guest  "INIT <kind> <sizeof params> <sizeof config> <params hex> <config hex>"
 *   guest -> host   "READY <context bytes>"               (or "ERR <status> <what>")
 *   host  -> guest  "STEP <state hex> <window hex> <applied hex> <n> <n IMU samples hex>
 *                     <has fix> <fix hex> <has bias> <gyro bias hex> <accel bias hex>"
 *   guest -> host   "CMD <command hex> <has prediction 0/1> <predicted state hex>"
 *   host  -> guest  "END"                                 (the guest exits 0)
 *
 * Linked as trace.c is, by crates/neuroquad-ffi/tests/arm/pil.sh, and also for the host against
 * the host's flight staticlib (the reference the processor must equal; plain stdin/stdout).
 */
#include "neuroquad.h"

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define MAX_LINE 16384

#ifndef __arm__
/* The host's precompiled `core` refers to the unwinder's personality routine even in a
 * panic = "abort" build; nothing here unwinds (see nostd_smoke.c). */
void rust_eh_personality(void);
void rust_eh_personality(void) {}
#endif

static _Alignas(NQ_CONTROLLER_CONTEXT_ALIGN) unsigned char controller_mem[NQ_CONTROLLER_CONTEXT_MAX];
static char line[MAX_LINE];
static NqImuMeasurement samples[NQ_MAX_IMU_SAMPLES];

/* A decimal field after spaces; returns the rest or NULL. */
static const char *number(const char *p, unsigned *out) {
    while (*p == ' ') {
        p++;
    }
    if (*p < '0' || *p > '9') {
        return NULL;
    }
    unsigned v = 0;
    while (*p >= '0' && *p <= '9') {
        v = v * 10u + (unsigned)(*p++ - '0');
    }
    *out = v;
    return p;
}

static int hexval(char c) {
    if (c >= '0' && c <= '9') {
        return c - '0';
    }
    if (c >= 'a' && c <= 'f') {
        return c - 'a' + 10;
    }
    return -1;
}

/* Decode one space-separated field of 2 n hex digits into dst; returns the rest or NULL. */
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

static void hex(const void *src, size_t n) {
    const unsigned char *s = src;
    static const char digits[] = "0123456789abcdef";
    for (size_t i = 0; i < n; i++) {
        putchar(digits[s[i] >> 4]);
        putchar(digits[s[i] & 15]);
    }
}

static int read_line(void) {
    if (!fgets(line, sizeof line, stdin)) {
        return 0;
    }
    line[strcspn(line, "\r\n")] = '\0';
    return 1;
}

int main(void) {
    setvbuf(stdout, NULL, _IOFBF, 1024);
    unsigned kind = 0, params_size = 0, config_size = 0;
    int used = 0;
    if (!read_line() ||
        sscanf(line, "INIT %u %u %u %n", &kind, &params_size, &config_size, &used) != 3 ||
        params_size != sizeof(NqParams) || config_size != sizeof(NqControllerConfig)) {
        printf("ERR 0 the INIT line (or the struct sizes: params %u, config %u here)\n",
               (unsigned)sizeof(NqParams), (unsigned)sizeof(NqControllerConfig));
        fflush(stdout);
        return 1;
    }
    NqParams params;
    NqControllerConfig config;
    const char *p = unhex(line + used, &params, sizeof params);
    p = p ? unhex(p, &config, sizeof config) : NULL;
    if (!p) {
        printf("ERR 0 the INIT line's hex\n");
        fflush(stdout);
        return 1;
    }
    NqStatus s = nq_controller_init(controller_mem, sizeof controller_mem, kind, &params, &config);
    if (s != NQ_STATUS_OK) {
        printf("ERR %d nq_controller_init\n", (int)s);
        fflush(stdout);
        return 1;
    }
    NqController *ctx = (NqController *)controller_mem;
    printf("READY %u\n", (unsigned)nq_controller_size());
    fflush(stdout);

    NqState state, predicted;
    NqRefWindow window;
    NqThrusts applied;
    NqCommand cmd;
    while (read_line()) {
        if (strcmp(line, "END") == 0) {
            return 0;
        }
        if (strncmp(line, "STEP ", 5) != 0) {
            printf("ERR 0 unknown message\n");
            fflush(stdout);
            return 1;
        }
        NqMeasurements m;
        memset(&m, 0, sizeof m);
        unsigned n = 0, has_fix = 0, has_bias = 0;
        p = unhex(line + 5, &state, sizeof state);
        p = p ? unhex(p, &window, sizeof window) : NULL;
        p = p ? unhex(p, &applied, sizeof applied) : NULL;
        p = p ? number(p, &n) : NULL;
        if (p && n > NQ_MAX_IMU_SAMPLES) {
            p = NULL;
        }
        for (unsigned i = 0; p && i < n; i++) {
            p = unhex(p, &samples[i], sizeof samples[i]);
        }
        p = p ? number(p, &has_fix) : NULL;
        p = p ? unhex(p, &m.fix, sizeof m.fix) : NULL;
        p = p ? number(p, &has_bias) : NULL;
        p = p ? unhex(p, m.bias_gyro, sizeof m.bias_gyro) : NULL;
        p = p ? unhex(p, m.bias_accel, sizeof m.bias_accel) : NULL;
        m.imu = samples;
        m.imu_len = n;
        m.has_fix = (uint8_t)has_fix;
        m.has_bias = (uint8_t)has_bias;
        if (!p) {
            printf("ERR 0 the STEP line's hex\n");
            fflush(stdout);
            return 1;
        }
        memset(&cmd, 0, sizeof cmd);
        memset(&predicted, 0, sizeof predicted);
        s = nq_controller_step_measured(ctx, &m, &state, &window, &applied, &cmd);
        if (s != NQ_STATUS_OK) {
            printf("ERR %d nq_controller_step_measured\n", (int)s);
            fflush(stdout);
            return 1;
        }
        /* The bytes after `saturated` are padding: whatever the library's copy of the struct
         * left there (its stack differs between builds), not part of the command. */
        size_t end = offsetof(NqCommand, saturated) + sizeof cmd.saturated;
        memset((unsigned char *)&cmd + end, 0, sizeof cmd - end);
        int has_prediction = nq_controller_predicted_next(ctx, &predicted) == NQ_STATUS_OK;
        fputs("CMD ", stdout);
        hex(&cmd, sizeof cmd);
        printf(" %d ", has_prediction);
        hex(&predicted, sizeof predicted);
        putchar('\n');
        fflush(stdout);
    }
    return 1;
}
