/*
 * nq_app.c: the paper's neural sliding-mode controller (`neural-smc`, neuroquad-ffi) as the
 * Crazyflie's out-of-tree controller.
 *
 * Two tasks share the work, because a step needs more stack than the stabilizer task has
 * (README.md, "Tasks, timing and memory"):
 *   - controllerOutOfTree() runs in the stabilizer task at 1 kHz. Every 10th tick it copies
 *     the setpoint, the state estimate and the gyro into `shared` and wakes the app task; on
 *     every tick it hands the latest force-torque command to the firmware.
 *   - appMain() is the app task (CONFIG_APP_PRIORITY, CONFIG_APP_STACKSIZE in app-config):
 *     it maps the snapshot onto the ABI (nq_map.c), runs nq_controller_step and publishes the
 *     command. The command computed from the state at tick k is applied from the tick after
 *     the step finishes (about 1-2 ms later, logged as nqctrl.stepUs).
 *
 * The controller flies position setpoints (x, y, z in modeAbs, e.g. the high-level
 * commander's). Any other setpoint idles the motors (zero force and torque) and the
 * controller is reset before it flies again, so the identifier never learns on the ground.
 */
#include <stdbool.h>
#include <stdint.h>
#include <string.h>

#include "app.h"
#include "FreeRTOS.h"
#include "semphr.h"
#include "task.h"

#include "controller.h"
#include "log.h"
#include "param.h"
#include "usec_time.h"

#define DEBUG_MODULE "NQCTRL"
#include "debug.h"

#include "neuroquad.h"
#include "nq_map.h"

#define NQ_TS (1.0 / NQ_CF_RATE_HZ)

/* The controller context: static memory, no heap (nq_controller_size() bytes are used). */
static _Alignas(NQ_CONTROLLER_CONTEXT_ALIGN) uint8_t ctx_mem[NQ_CONTROLLER_CONTEXT_MAX];
#define CTX ((NqController *)ctx_mem)

static NqParams params;
static bool ready;

/* What the two tasks exchange, under taskENTER_CRITICAL (copies of a few hundred bytes). */
static struct {
    setpoint_t setpoint;
    state_t state;
    Axis3f gyro;
    control_t output;
} shared;
static SemaphoreHandle_t wake;

/* Logged: step time, last status, whether the controller flies, free stack of the app task. */
static uint32_t step_us;
static int32_t last_status;
static uint8_t active;
static uint32_t stack_free_words;

void controllerOutOfTreeInit(void) {
    NqControllerConfig config;
    const char *field = NULL;
    nqcf_params(&params, NQ_TS);
    nqcf_config(&config, NQ_TS);
    NqStatus s =
        nq_controller_config_validate(NQ_CONTROLLER_KIND_NEURAL_SMC, &params, &config, &field);
    if (s == NQ_STATUS_OK) {
        s = nq_controller_init(ctx_mem, sizeof ctx_mem, NQ_CONTROLLER_KIND_NEURAL_SMC, &params,
                               &config);
    }
    if (s != NQ_STATUS_OK) {
        DEBUG_PRINT("neuroquad init failed: %s (%s)\n", nq_status_str(s), field ? field : "-");
    }
    ready = s == NQ_STATUS_OK;
    nqcf_idle(&shared.output);
}

bool controllerOutOfTreeTest(void) {
    return ready && nq_abi_version() == NQ_ABI_VERSION && nq_controller_size() <= sizeof ctx_mem;
}

void controllerOutOfTree(control_t *control, const setpoint_t *setpoint,
                         const sensorData_t *sensors, const state_t *state,
                         const stabilizerStep_t stabilizerStep) {
    if (RATE_DO_EXECUTE(NQ_CF_RATE_HZ, stabilizerStep)) {
        taskENTER_CRITICAL();
        shared.setpoint = *setpoint;
        shared.state = *state;
        shared.gyro = sensors->gyro;
        taskEXIT_CRITICAL();
        if (wake) {
            xSemaphoreGive(wake);
        }
    }
    taskENTER_CRITICAL();
    *control = shared.output;
    taskEXIT_CRITICAL();
}

void appMain(void) {
    wake = xSemaphoreCreateBinary();
    NqCfYaw yaw = {0};
    bool flying = false;
    NqThrusts applied;
    for (;;) {
        xSemaphoreTake(wake, portMAX_DELAY);
        setpoint_t sp;
        state_t st;
        sensorData_t sensors;
        memset(&sensors, 0, sizeof sensors);
        taskENTER_CRITICAL();
        sp = shared.setpoint;
        st = shared.state;
        sensors.gyro = shared.gyro;
        taskEXIT_CRITICAL();

        NqState x;
        NqRefWindow window;
        control_t out;
        nqcf_state(&st, &sensors, &yaw, &x);
        if (!ready || !nqcf_reference(&sp, &x, &yaw, NQ_TS, &window)) {
            flying = false;
            nqcf_idle(&out);
        } else {
            if (!flying) {
                /* A fresh identifier for every flight; the rotors are taken to deliver the
                 * hover thrust before the first step. */
                nq_controller_reset(CTX);
                for (int i = 0; i < 4; i++) {
                    applied.thrust[i] = params.mass * params.gravity / 4.0;
                }
                flying = true;
            }
            NqCommand cmd;
            uint64_t t0 = usecTimestamp();
            NqStatus s = nq_controller_step(CTX, &x, &window, &applied, &cmd);
            step_us = (uint32_t)(usecTimestamp() - t0);
            last_status = s;
            if (s == NQ_STATUS_OK) {
                nqcf_output(&cmd, &out);
                /* No per-motor measurement: the identifier trains on what was commanded. */
                applied = cmd.thrusts;
            } else {
                /* A non-finite estimate or the Euler singularity (a tumble): stop the motors,
                 * as the firmware's supervisor would. */
                nqcf_idle(&out);
                flying = false;
            }
        }
        active = flying;
        stack_free_words = uxTaskGetStackHighWaterMark(NULL);
        taskENTER_CRITICAL();
        shared.output = out;
        taskEXIT_CRITICAL();
    }
}

LOG_GROUP_START(nqctrl)
LOG_ADD(LOG_UINT32, stepUs, &step_us)
LOG_ADD(LOG_INT32, status, &last_status)
LOG_ADD(LOG_UINT8, active, &active)
LOG_ADD(LOG_UINT32, stackFree, &stack_free_words)
LOG_GROUP_STOP(nqctrl)
