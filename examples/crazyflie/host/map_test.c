/*
 * map_test.c: the Crazyflie mapping (../src/nq_map.c) tested on a PC against stand-ins of the
 * firmware's types (this folder), built and run by .ci/run with the host staticlib (feature
 * `sim`):
 *
 *   1. frame and unit conversions, case by case (legacy pitch, world -> body velocity, yaw
 *      unwrapping, gyro units, the reference window, the force-torque output);
 *   2. the sign of the first command for a reference offset along each axis;
 *   3. a closed loop: a simulated Crazyflie (the simulator with nqcf_params' vehicle, 100 Hz)
 *      flying a figure eight with a yaw ramp through two full turns, every state passed
 *      through the firmware's representation (floats, quaternion, world velocity, deg/s)
 *      and back through nq_map.c. A wrong sign or frame anywhere loses the vehicle.
 */
#include "nq_map.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#define PI 3.14159265358979323846
#define DEG (PI / 180.0)

static int failures = 0;

static void near(double got, double want, double tol, const char *what) {
    if (!(fabs(got - want) <= tol)) {
        fprintf(stderr, "FAILED %s: got %.9g, want %.9g (tol %.1e)\n", what, got, want, tol);
        failures++;
    }
}

static void expect(int ok, const char *what) {
    if (!ok) {
        fprintf(stderr, "FAILED %s\n", what);
        failures++;
    }
}

/* The firmware's representation of a paper-convention state (what its estimator outputs). */
static void to_firmware(const NqState *x, state_t *st, sensorData_t *se) {
    double cf = cos(x->phi / 2), sf = sin(x->phi / 2), ct = cos(x->theta / 2);
    double stt = sin(x->theta / 2), cp = cos(x->psi / 2), sp = sin(x->psi / 2);
    memset(st, 0, sizeof *st);
    memset(se, 0, sizeof *se);
    st->attitudeQuaternion.w = (float)(cf * ct * cp + sf * stt * sp);
    st->attitudeQuaternion.x = (float)(sf * ct * cp - cf * stt * sp);
    st->attitudeQuaternion.y = (float)(cf * stt * cp + sf * ct * sp);
    st->attitudeQuaternion.z = (float)(cf * ct * sp - sf * stt * cp);
    st->attitude.roll = (float)(x->phi / DEG);
    st->attitude.pitch = (float)(-x->theta / DEG); /* legacy: inverted */
    st->attitude.yaw = (float)(atan2(sin(x->psi), cos(x->psi)) / DEG);
    /* World velocity R [u v w], R = Rz(psi) Ry(theta) Rx(phi). */
    double c1 = cos(x->phi), s1 = sin(x->phi), c2 = cos(x->theta), s2 = sin(x->theta);
    double c3 = cos(x->psi), s3 = sin(x->psi);
    double R[3][3] = {
        {c2 * c3, s1 * s2 * c3 - c1 * s3, c1 * s2 * c3 + s1 * s3},
        {c2 * s3, s1 * s2 * s3 + c1 * c3, c1 * s2 * s3 - s1 * c3},
        {-s2, s1 * c2, c1 * c2},
    };
    double b[3] = {x->u, x->v, x->w};
    st->velocity.x = (float)(R[0][0] * b[0] + R[0][1] * b[1] + R[0][2] * b[2]);
    st->velocity.y = (float)(R[1][0] * b[0] + R[1][1] * b[1] + R[1][2] * b[2]);
    st->velocity.z = (float)(R[2][0] * b[0] + R[2][1] * b[1] + R[2][2] * b[2]);
    st->position.x = (float)x->x;
    st->position.y = (float)x->y;
    st->position.z = (float)x->z;
    se->gyro.x = (float)(x->p / DEG);
    se->gyro.y = (float)(x->q / DEG);
    se->gyro.z = (float)(x->r / DEG);
}

static void position_setpoint(setpoint_t *sp, const NqRefPoint *r) {
    memset(sp, 0, sizeof *sp);
    sp->mode.x = sp->mode.y = sp->mode.z = sp->mode.yaw = modeAbs;
    sp->position.x = (float)r->pos[0];
    sp->position.y = (float)r->pos[1];
    sp->position.z = (float)r->pos[2];
    sp->velocity.x = (float)r->vel[0];
    sp->velocity.y = (float)r->vel[1];
    sp->velocity.z = (float)r->vel[2];
    sp->acceleration.x = (float)r->acc[0];
    sp->acceleration.y = (float)r->acc[1];
    sp->acceleration.z = (float)r->acc[2];
    sp->attitude.yaw = (float)(atan2(sin(r->yaw), cos(r->yaw)) / DEG); /* (-180, 180] */
}

static void conversions(void) {
    state_t st;
    sensorData_t se;
    NqState x, back;
    NqCfYaw yaw;

    /* Nose down by 10 deg: the paper's theta = +10 deg (thrust toward +x); the firmware's
     * legacy pitch says -10, the quaternion is a +10 deg turn about +y. */
    memset(&x, 0, sizeof x);
    x.theta = 10 * DEG;
    x.z = 1.0;
    to_firmware(&x, &st, &se);
    near(st.attitude.pitch, -10.0, 1e-5, "legacy pitch is inverted");
    near(st.attitudeQuaternion.y, sin(5 * DEG), 1e-7, "quaternion about +y");
    memset(&yaw, 0, sizeof yaw);
    nqcf_state(&st, &se, &yaw, &back);
    near(back.theta, 10 * DEG, 1e-6, "theta from the quaternion");
    near(back.phi, 0.0, 1e-7, "phi");

    /* Heading 90 deg, flying along world +x: in the body, that is -b2 (b2 points to -x). */
    memset(&x, 0, sizeof x);
    x.psi = 90 * DEG;
    memset(&st, 0, sizeof st);
    st.attitudeQuaternion.w = (float)cos(45 * DEG);
    st.attitudeQuaternion.z = (float)sin(45 * DEG);
    st.velocity.x = 1.0f;
    memset(&se, 0, sizeof se);
    se.gyro.x = 57.29578f;
    memset(&yaw, 0, sizeof yaw);
    nqcf_state(&st, &se, &yaw, &back);
    near(back.psi, 90 * DEG, 1e-6, "psi");
    near(back.u, 0.0, 1e-6, "u");
    near(back.v, -1.0, 1e-6, "v = -1 (world +x is body -b2)");
    near(back.p, 1.0, 1e-6, "gyro deg/s -> rad/s");

    /* Yaw unwrapping: 170 deg then -170 deg is a 20 deg turn, to 190 deg. */
    memset(&x, 0, sizeof x);
    memset(&yaw, 0, sizeof yaw);
    x.psi = 170 * DEG;
    to_firmware(&x, &st, &se);
    nqcf_state(&st, &se, &yaw, &back);
    x.psi = -170 * DEG;
    to_firmware(&x, &st, &se);
    nqcf_state(&st, &se, &yaw, &back);
    near(back.psi, 190 * DEG, 1e-5, "yaw unwrapped through 180 deg");

    /* The window: constant-acceleration extrapolation; yaw nearest the current heading. */
    setpoint_t sp;
    NqRefPoint r = {{1.0, 2.0, 3.0}, {0.5, 0.0, 0.0}, {0.0, 0.0, 1.0}, 100 * DEG, 0.0};
    position_setpoint(&sp, &r);
    NqRefWindow w;
    back.psi = (360.0 + 10.0) * DEG; /* one turn and 10 deg */
    expect(nqcf_reference(&sp, &back, &yaw, 0.01, &w) == 1, "position setpoint flies");
    near(w.points[2].pos[0], 1.0 + 0.5 * 0.02, 1e-6, "x(k+2)");
    near(w.points[2].pos[2], 3.0 + 0.5 * 1.0 * 0.02 * 0.02, 1e-6, "z(k+2)");
    near(w.points[1].vel[2], 0.01, 1e-6, "vz(k+1)");
    near(w.points[0].yaw, (360.0 + 100.0) * DEG, 1e-5, "yaw reference near the heading");
    sp.mode.yaw = modeVelocity;
    sp.attitudeRate.yaw = 90.0f;
    double before = yaw.reference;
    nqcf_reference(&sp, &back, &yaw, 0.01, &w);
    near(yaw.reference - before, 0.9 * DEG, 1e-6, "yaw-rate mode integrates");
    near(w.points[2].yaw - w.points[0].yaw, 2 * 0.9 * DEG, 1e-6, "yaw window");
    sp.mode.z = modeVelocity;
    expect(nqcf_reference(&sp, &back, &yaw, 0.01, &w) == 0, "a velocity setpoint idles");

    /* The output: the allocated wrench, force-torque mode. */
    NqCommand cmd;
    memset(&cmd, 0, sizeof cmd);
    cmd.allocated.roll = 1e-3;
    cmd.allocated.pitch = -2e-3;
    cmd.allocated.yaw = 5e-4;
    cmd.allocated.thrust = 0.3;
    control_t c;
    nqcf_output(&cmd, &c);
    expect(c.controlMode == controlModeForceTorque, "force-torque mode");
    near(c.thrustSi, 0.3, 1e-7, "thrustSi");
    near(c.torqueX, 1e-3, 1e-9, "torqueX");
    near(c.torqueY, -2e-3, 1e-9, "torqueY");
    near(c.torqueZ, 5e-4, 1e-9, "torqueZ");
    nqcf_idle(&c);
    near(c.thrustSi, 0.0, 0.0, "idle");
}

static _Alignas(NQ_CONTROLLER_CONTEXT_ALIGN) unsigned char mem[NQ_CONTROLLER_CONTEXT_MAX];

/* First command for a reference offset `d` (m) along axis `axis` (3 = yaw, rad) from a hover. */
static control_t first_command(int axis, double d) {
    NqParams p;
    NqControllerConfig c;
    nqcf_params(&p, 0.01);
    nqcf_config(&c, 0.01);
    nq_controller_init(mem, sizeof mem, NQ_CONTROLLER_KIND_NEURAL_SMC, &p, &c);
    NqState x;
    memset(&x, 0, sizeof x);
    x.z = 1.0;
    NqRefPoint r = {{0.0, 0.0, 1.0}, {0, 0, 0}, {0, 0, 0}, 0.0, 0.0};
    if (axis < 3) {
        r.pos[axis] += d;
    } else {
        r.yaw = d;
    }
    state_t st;
    sensorData_t se;
    setpoint_t sp;
    NqCfYaw yaw;
    memset(&yaw, 0, sizeof yaw);
    to_firmware(&x, &st, &se);
    position_setpoint(&sp, &r);
    NqState xs;
    NqRefWindow w;
    nqcf_state(&st, &se, &yaw, &xs);
    nqcf_reference(&sp, &xs, &yaw, 0.01, &w);
    NqThrusts a;
    for (int i = 0; i < 4; i++) {
        a.thrust[i] = p.mass * p.gravity / 4;
    }
    NqCommand cmd;
    control_t out;
    memset(&out, 0, sizeof out);
    NqStatus s = nq_controller_step((NqController *)mem, &xs, &w, &a, &cmd);
    expect(s == NQ_STATUS_OK, "step");
    nqcf_output(&cmd, &out);
    return out;
}

static void signs(void) {
    NqParams p;
    nqcf_params(&p, 0.01);
    const char *field = NULL;
    NqControllerConfig c;
    nqcf_config(&c, 0.01);
    NqStatus s = nq_controller_config_validate(NQ_CONTROLLER_KIND_NEURAL_SMC, &p, &c, &field);
    if (s != NQ_STATUS_OK) {
        fprintf(stderr, "FAILED Crazyflie configuration: %s (%s)\n", nq_status_str(s),
                field ? field : "-");
        failures++;
        return;
    }
    control_t hover = first_command(0, 0.0);
    near(hover.thrustSi, p.mass * p.gravity, 1e-3 * p.mass * p.gravity, "hover holds the weight");
    near(hover.torqueX, 0.0, 1e-12, "hover: no roll moment");
    near(hover.torqueY, 0.0, 1e-12, "hover: no pitch moment");
    /* Forward (+x): pitch nose down, a positive moment about +y. */
    control_t fx = first_command(0, 0.2);
    expect(fx.torqueY > 0.0 && fabs(fx.torqueX) < 1e-9, "+x reference: torqueY > 0");
    /* Left (+y): roll right side down... tilt the thrust to +y, a negative moment about +x. */
    control_t fy = first_command(1, 0.2);
    expect(fy.torqueX < 0.0 && fabs(fy.torqueY) < 1e-9, "+y reference: torqueX < 0");
    /* Up: more thrust. */
    control_t fz = first_command(2, 0.2);
    expect(fz.thrustSi > hover.thrustSi, "+z reference: more thrust");
    /* Counter-clockwise yaw (seen from above): a positive moment about +z. */
    control_t fyaw = first_command(3, 10 * DEG);
    expect(fyaw.torqueZ > 0.0, "+yaw reference: torqueZ > 0");
    printf("first commands: hover %.4f N, +x torqueY %.2e, +y torqueX %.2e, +yaw torqueZ "
           "%.2e N m\n",
           hover.thrustSi, fx.torqueY, fy.torqueX, fyaw.torqueZ);
}

#ifdef NQ_FEATURE_SIM
static void closed_loop(void) {
    NqParams p;
    NqControllerConfig c;
    nqcf_params(&p, 1.0 / NQ_CF_RATE_HZ);
    nqcf_config(&c, 1.0 / NQ_CF_RATE_HZ);
    char toml[2048];
    snprintf(toml, sizeof toml,
             "name = \"crazyflie_figure8\"\n"
             "duration_s = 40.0\nsettle_s = 10.0\nseed = 3\n"
             "[airframe]\ninertia_kg_m2 = [%.17g, %.17g, %.17g]\nmass_kg = %.17g\n"
             "thrust_max_n = %.17g\nk_s_m = %.17g\narm_m = %.17g\nrotor_height_m = 0.0\n"
             "gravity_m_s2 = %.17g\nts_s = %.17g\n"
             "[plant]\ndrag = true\ncd = 0.002\nflapping = false\n"
             "[trajectory]\njoin_s = 3.0\n"
             "[trajectory.path]\nkind = \"figure8\"\nhalf_width_m = 0.5\nperiod_s = 12.0\n"
             "altitude_m = 1.0\n"
             "[trajectory.yaw]\nkind = \"ramp\"\nrate_deg_s = 20.0\n",
             p.inertia[0], p.inertia[1], p.inertia[2], p.mass, p.thrust_max, p.k_s, p.arm,
             p.gravity, p.ts);
    NqSim *sim = NULL;
    char err[512];
    if (nq_sim_new(NQ_SCENARIO_SOURCE_TOML, toml, NULL, 0, &sim, err, sizeof err) !=
        NQ_STATUS_OK) {
        fprintf(stderr, "FAILED scenario: %s\n", err);
        failures++;
        return;
    }
    nq_controller_init(mem, sizeof mem, NQ_CONTROLLER_KIND_NEURAL_SMC, &p, &c);
    NqController *ctx = (NqController *)mem;
    NqCfYaw yaw;
    memset(&yaw, 0, sizeof yaw);
    NqObservation o;
    NqTransition tr;
    double se2 = 0.0, worst = 0.0, max_torque = 0.0;
    int scored = 0, steps = 0;
    while (nq_sim_observe(sim, &o) == NQ_STATUS_OK && o.status == NQ_SIM_STATUS_RUNNING) {
        state_t st;
        sensorData_t se;
        setpoint_t sp;
        to_firmware(&o.state, &st, &se);
        position_setpoint(&sp, &o.reference.points[0]);
        NqState x;
        NqRefWindow w;
        nqcf_state(&st, &se, &yaw, &x);
        nqcf_reference(&sp, &x, &yaw, p.ts, &w);
        NqCommand cmd;
        NqStatus s = nq_controller_step(ctx, &x, &w, &o.applied, &cmd);
        if (s != NQ_STATUS_OK) {
            fprintf(stderr, "FAILED step at t = %.2f: %s\n", o.t, nq_status_str(s));
            failures++;
            break;
        }
        control_t out;
        nqcf_output(&cmd, &out);
        if (fabs(out.torqueX) > max_torque) {
            max_torque = fabs(out.torqueX);
        }
        if (nq_sim_step(sim, &cmd.thrusts, &tr) != NQ_STATUS_OK) {
            break;
        }
        steps++;
        if (tr.t >= 10.0) {
            double ex = tr.state.x - tr.reference.pos[0], ey = tr.state.y - tr.reference.pos[1];
            double ez = tr.state.z - tr.reference.pos[2];
            double e = sqrt(ex * ex + ey * ey + ez * ez);
            se2 += e * e;
            worst = e > worst ? e : worst;
            scored++;
        }
    }
    uint32_t status = 0;
    nq_sim_status(sim, &status);
    if (status != NQ_SIM_STATUS_COMPLETED) {
        nq_sim_error(sim, err, sizeof err);
        fprintf(stderr, "FAILED closed loop after %d steps: %s\n", steps, err);
        failures++;
    }
    double rmse = scored ? sqrt(se2 / scored) : INFINITY;
    printf("simulated Crazyflie, figure eight + 20 deg/s yaw ramp through the firmware types: "
           "%d steps, position RMSE %.2f mm, max %.2f mm, yaw %.0f deg, max |torqueX| %.2e N m\n",
           steps, 1e3 * rmse, 1e3 * worst, yaw.unwrapped / DEG, max_torque);
    expect(yaw.unwrapped > 700 * DEG, "the yaw ramp wound through two turns");
    /* Measured 1.78 mm RMSE, 2.52 mm largest (noise-free, no motor lag, deterministic): a
     * frame or sign error loses the vehicle, a unit or scale error costs far more. */
    expect(rmse < 0.0025, "position RMSE under 2.5 mm");
    expect(worst < 0.0035, "largest error under 3.5 mm");
    nq_sim_free(sim);
}
#endif

int main(void) {
    conversions();
    signs();
#ifdef NQ_FEATURE_SIM
    closed_loop();
#endif
    if (failures) {
        fprintf(stderr, "%d failure(s)\n", failures);
        return 1;
    }
    printf("crazyflie mapping: all checks passed\n");
    return 0;
}
