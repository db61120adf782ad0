"""The law of ``neuroquad-core/src/se3.rs`` (geometric SE(3) tracking, Lee, Leok and McClamroch,
with an integrator and a tilt limit) and ``mixer::allocate``, ported line by line to Python
floats, in the same order of operations as the Rust code so the two differ only by the
round-off of the platform's ``sin``/``cos``/``hypot``/``sqrt`` against Rust's ``libm``.

The gains are the ones the built-in ``se3`` reports in its summary (``params["ctrl.kx_x"]`` ...),
so the port flies exactly the configuration the scenario gives the built-in.
"""

import math


def clamp(v, lo, hi):
    # Rust's `math::clamp`: NaN goes to `lo`.
    if v >= hi:
        return hi
    if v >= lo:
        return v
    return lo


def sat(v, limit):
    return clamp(v, -limit, limit)


def rotation(phi, theta, psi):
    sf, cf = math.sin(phi), math.cos(phi)
    st, ct = math.sin(theta), math.cos(theta)
    sp, cp = math.sin(psi), math.cos(psi)
    return [
        [ct * cp, sf * st * cp - cf * sp, cf * st * cp + sf * sp],
        [ct * sp, sf * st * sp + cf * cp, cf * st * sp - sf * cp],
        [-st, sf * ct, cf * ct],
    ]


def matvec(m, v):
    return [m[i][0] * v[0] + m[i][1] * v[1] + m[i][2] * v[2] for i in range(3)]


def transpose(m):
    return [[m[j][i] for j in range(3)] for i in range(3)]


def matmul(a, b):
    return [[a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j] for j in range(3)] for i in range(3)]


def cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def norm(v):
    return math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])


def allocate(p, roll, pitch, yaw, thrust):
    """`mixer::allocate`: keep collective thrust, then roll/pitch, give up yaw first."""
    tmax, arm, k_s = p["thrust_max"], p["arm"], p["k_s"]
    c = clamp(thrust / 4.0, 0.0, tmax)
    pp = pitch / (2.0 * arm)
    r = roll / (2.0 * arm)
    room = min(c, tmax - c)
    need = max(abs(pp), abs(r))
    if need > room:
        s = room / need if need > 0.0 else 0.0
        pp *= s
        r *= s
    y_req = yaw / (4.0 * k_s)
    y_hi = min(tmax - c - abs(pp), c - abs(r))
    y_lo = min(c - abs(pp), tmax - c - abs(r))
    y = clamp(y_req, -max(y_lo, 0.0), max(y_hi, 0.0))
    t = [c + y - pp, c + y + pp, c - y + r, c - y - r]
    return [clamp(v, 0.0, tmax) for v in t]


class Se3Port:
    """The SE(3) controller as a Python controller object (``reset()`` / ``step(obs)``)."""

    name = "se3-python"

    def __init__(self, params, summary_params):
        g = summary_params
        self.p = params
        self.kx = [g["ctrl.kx_x"], g["ctrl.kx_y"], g["ctrl.kx_z"]]
        self.kv = [g["ctrl.kv_x"], g["ctrl.kv_y"], g["ctrl.kv_z"]]
        self.ki = [g["ctrl.ki_x"], g["ctrl.ki_y"], g["ctrl.ki_z"]]
        self.kr = [g["ctrl.kr_1"], g["ctrl.kr_2"], g["ctrl.kr_3"]]
        self.komega = [g["ctrl.komega_1"], g["ctrl.komega_2"], g["ctrl.komega_3"]]
        self.max_tilt = g["ctrl.max_tilt_rad"]
        self.integral_error_limit = g["ctrl.integral_error_limit_m"]
        self.integral_force_limit = g["ctrl.integral_force_limit_n"]
        self.min_lift = g["ctrl.min_lift_n"]
        self.reset()

    def reset(self):
        self.integral = [0.0, 0.0, 0.0]

    def step(self, obs):
        x = obs.state.tolist()
        ref = obs.reference[0].tolist()
        phi, theta, psi = x[0], x[1], x[2]
        omega = x[3:6]
        pos, vel_body = x[6:9], x[9:12]
        r_pos, r_vel, r_acc, r_yaw, r_yaw_rate = ref[0:3], ref[3:6], ref[6:9], ref[9], ref[10]
        p = self.p
        m = p["mass"]
        rot = rotation(phi, theta, psi)

        ex = [pos[i] - r_pos[i] for i in range(3)]
        v = matvec(rot, vel_body)
        ev = [v[i] - r_vel[i] for i in range(3)]

        # desired_force
        f = [-self.kx[i] * ex[i] - self.kv[i] * ev[i] - self.ki[i] * self.integral[i] + m * r_acc[i] for i in range(3)]
        f[2] += m * p["gravity"]
        lift = tilt = False
        if f[2] < self.min_lift or math.isnan(f[2]):
            f[2] = self.min_lift
            lift = True
        horizontal = math.hypot(f[0], f[1])
        allowed = f[2] * math.tan(self.max_tilt)
        if horizontal > allowed:
            s = allowed / horizontal
            f[0] *= s
            f[1] *= s
            tilt = True

        n = norm(f)
        b3d = [fi / n for fi in f] if (math.isfinite(n) and n > 1e-9) else [0.0, 0.0, 1.0]
        # desired_attitude
        s, c = math.sin(r_yaw), math.cos(r_yaw)
        body_b1 = [rot[0][0], rot[1][0], rot[2][0]]
        b2d = [0.0, 1.0, 0.0]
        for b1c in ([c, s, 0.0], body_b1, [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]):
            w = cross(b3d, b1c)
            nw = norm(w)
            if nw > 1e-6:
                b2d = [wi / nw for wi in w]
                break
        b1d = cross(b2d, b3d)
        rd = [[b1d[i], b2d[i], b3d[i]] for i in range(3)]

        rdt, rott = transpose(rd), transpose(rot)
        a, b = matmul(rdt, rot), matmul(rott, rd)
        sk = [[a[i][j] - b[i][j] for j in range(3)] for i in range(3)]
        e_r = [0.5 * sk[2][1], 0.5 * sk[0][2], 0.5 * sk[1][0]]
        omega_d = matvec([[r_yaw_rate * rdt[i][j] for j in range(3)] for i in range(3)], [0.0, 0.0, 1.0])
        rr = matvec(matmul(rott, rd), omega_d)
        e_omega = [omega[i] - rr[i] for i in range(3)]
        j = p["inertia"]
        j_omega = [j[i] * omega[i] for i in range(3)]
        gyro = cross(omega, j_omega)
        moment = [-self.kr[i] * e_r[i] - self.komega[i] * e_omega[i] + gyro[i] for i in range(3)]
        thrust = f[0] * rot[0][2] + f[1] * rot[1][2] + f[2] * rot[2][2]
        out = allocate(p, moment[0], moment[1], moment[2], thrust)

        # integrate
        for i in range(3):
            if self.ki[i] <= 0.0:
                self.integral[i] = 0.0
                continue
            if (tilt if i < 2 else lift):
                continue
            lim = self.integral_force_limit / self.ki[i]
            nxt = self.integral[i] + p["ts"] * sat(ex[i], self.integral_error_limit)
            if math.isfinite(ex[i]):
                self.integral[i] = sat(nxt, lim)
        return out
