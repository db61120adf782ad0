"""Your own controller in Python, on the simulator's plant, next to the paper's.

A cascaded PD (position PD with gravity and reference-acceleration feed-forward -> desired
thrust vector -> roll/pitch references -> attitude PD on the Euler angles -> the rotor thrusts
of eq. 5) flies the built-in ``circle_wind`` scenario (1 m circle in 2 m/s wind with light
Dryden turbulence, blade flapping and drag) and is compared with ``neural-smc`` and ``se3`` on
the same plant, wind and seed. It is the Python twin of
``crates/neuroquad-sim/examples/custom_controller.rs`` and flies to the same numbers
(pos_rmse_m 0.1741, pos_max_err_m 0.4425).

Expect the PD to sit about 0.1 m downwind: without an integral term nothing cancels the steady
push of drag and flapping in the mean wind; the SE(3) baseline's integrator and the neural
identifier's learned disturbance remove it.

    python python/examples/custom_controller.py
"""

import math

import numpy as np

import neuroquad


class CascadedPd:
    """Position loop wn = 2 rad/s, attitude loop wn = 12 rad/s, tilt limited to 30 degrees."""

    name = "cascaded-pd"

    def __init__(self, params, pos_wn=2.0, pos_zeta=1.0, att_wn=12.0, att_zeta=0.8, max_tilt_deg=30.0):
        self.p = params
        self.kp, self.kd = pos_wn**2, 2 * pos_zeta * pos_wn
        self.ka, self.kw = att_wn**2, 2 * att_zeta * att_wn
        self.max_tilt = math.radians(max_tilt_deg)

    def reset(self):
        pass  # no internal state

    def step(self, obs):
        p = self.p
        phi, theta, psi, rp, rq, rr, x, y, z, u, v, w = obs.state
        ref = obs.reference[0]  # x, y, z, vx, vy, vz, ax, ay, az, yaw, yaw_rate
        sf, cf, st, ct, sp, cp = math.sin(phi), math.cos(phi), math.sin(theta), math.cos(theta), math.sin(psi), math.cos(psi)
        rot = np.array([
            [ct * cp, sf * st * cp - cf * sp, cf * st * cp + sf * sp],
            [ct * sp, sf * st * sp + cf * cp, cf * st * sp - sf * cp],
            [-st, sf * ct, cf * ct],
        ])
        # Position loop in inertial axes: the force for the desired acceleration.
        e_p = np.array([x, y, z]) - ref[0:3]
        e_v = rot @ np.array([u, v, w]) - ref[3:6]
        f = p["mass"] * (ref[6:9] - self.kp * e_p - self.kd * e_v + np.array([0.0, 0.0, p["gravity"]]))
        f[2] = max(f[2], 0.1 * p["mass"] * p["gravity"])
        horizontal, allowed = math.hypot(f[0], f[1]), f[2] * math.tan(self.max_tilt)
        if horizontal > allowed:
            f[:2] *= allowed / horizontal
        # Roll/pitch that point b3 along f for the reference heading (3-2-1 angles).
        s, c = math.sin(ref[9]), math.cos(ref[9])
        fx, fy = c * f[0] + s * f[1], -s * f[0] + c * f[1]
        theta_d, phi_d = math.atan2(fx, f[2]), math.asin(-fy / np.linalg.norm(f))
        # Attitude PD on the Euler angles (small angles) in N m, yaw error wrapped.
        yaw_err = math.remainder(psi - ref[9], 2 * math.pi)
        err = np.array([phi - phi_d, theta - theta_d, yaw_err])
        m = np.array(p["inertia"]) * (-self.ka * err - self.kw * np.array([rp, rq, rr]))
        thrust = float(f @ rot[:, 2])
        # Eq. (5) inverted: u1 = L (T3 - T4), u2 = L (T2 - T1), u3 = kS (T1 + T2 - T3 - T4).
        L, ks = p["arm"], p["k_s"]
        c4, yw, pt, rl = thrust / 4, m[2] / (4 * ks), m[1] / (2 * L), m[0] / (2 * L)
        t = np.array([c4 + yw - pt, c4 + yw + pt, c4 - yw + rl, c4 - yw - rl])
        return np.clip(t, 0.0, p["thrust_max"])  # the plant limits them anyway


def main():
    params = neuroquad.Sim("circle_wind").params
    result = neuroquad.compare(["circle_wind"], [CascadedPd(params), "neural-smc", "se3"])
    print(result.markdown.split("\n\n")[0])


if __name__ == "__main__":
    main()
