"""Where the rotors' thrust step comes from on the turbulent scenarios, and how low it can go.

    python3 python/bench/thrust_floor.py [--cli target/release/neuroquad] [--page FILE] [--json FILE]

Flies `neuroquad run` (CSV and summary, no figures) in a temporary folder and prints three
Markdown tables (``--page FILE`` also writes them into the ``<!-- measure:thrust-step -->``
block of FILE, ``docs/src/design/thrust-step.md``):

1. **Decomposition.** `neural-smc-vehicle`, `se3-tuned` and `indi` on the two suite scenarios
   whose thrust step is above the target (`LIMIT_N`) and on their training counterparts, as written and with
   each source removed (sensor noise, turbulence, gusts, the estimator, the transport delay,
   the motor lag), all of them, and all but the turbulence and gusts. Each run's step
   (`thrust_step_mean_n`, the mean |T_k - T_k-1| of the delivered thrusts over rotors and
   periods after `settle_s`) is split on the orthogonal basis of the `+` mixer (eq. 5): the
   collective `c = mean T`, the yaw share `y = (T1 + T2 - T3 - T4) / 4`, the pitch and roll
   shares `p = (T2 - T1) / 2`, `r = (T3 - T4) / 2`, so `T = c + y -+ p` (rotors 1, 2),
   `c - y +- r` (3, 4). "coll." is the step the collective alone makes (mean |dc|), "diff." the
   step the rest alone makes (mean over rotors of |dT_i - dc|), "c / y / rp %" the shares of
   the mean squared step of the collective (4 dc^2), the yaw (4 dy^2) and the roll/pitch pairs
   (2 dp^2 + 2 dr^2) (the squares add exactly on this basis, the absolute values do not).
2. **The disturbance's own change.** From the telemetry (body wind, body velocity, delivered
   thrusts, the flapping deltas), the aerodynamic force the plant applies, the quadratic drag
   `Cd |V_G| V_G` plus each rotor's flapping tilt `T_i sin(a) (du_i, dv_i)`, and its moment
   about the centre of mass; its mean change per period, and the per-rotor thrust step that
   cancelling that change exactly takes (the mean |dT_i| of eq. 5's inverse applied to the
   change of the body-z force and of the roll, pitch and yaw moments).
   Then `ideal_loop` on the same run's wind: a delay-free, lag-free, noise-free position PID
   per axis with the mean wind's force fed forward and a `WA` rad/s attitude loop, its RMSE and
   the step its commands make against its natural frequency, and at each controller's RMSE.
3. **Knobs.** Each controller along options that trade RMSE for step (and a grid of two of
   the default's), on every scenario above, against `se3-tuned`'s RMSE as written there.

``--json FILE`` writes every run's summary and analysis before any table is formatted.
Scenarios that set `layout` are refused (the split assumes the `+` mixer). A first block of
generated paragraphs states, per suite scenario, the numbers the note's
conclusions rest on.

Diagnosis only: no value here is a preset's.
"""

import argparse
import csv
import json
import math
import pathlib
import re
import shutil
import subprocess
import sys
import tempfile

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import page  # noqa: E402

REPO = page.REPO
SUITE = ["suite_outdoor_hover_turbulence", "suite_circle_3ms_gusts"]
TRAIN = ["train_outdoor_hover_fault", "train_outdoor_gnss_circle", "train_hover_gusts"]
CONTROLLERS = ["neural-smc-vehicle", "se3-tuned", "indi"]
SHORT = {"neural-smc-vehicle": "nv", "se3-tuned": "se3-tuned", "indi": "indi"}
LIMIT_N = 0.10

# The sources of section 1: (label, sections removed from the file, --set keys).
SOURCES = [
    ("as written", [], []),
    ("- noise", [], ["sensors.noise_scale=0"]),
    ("- turbulence", ["wind.turbulence"], []),
    ("- gusts", ["wind.gusts"], []),
    ("- estimator", [], ["estimator.kind=truth"]),
    ("- delay", [], ["actuators.delay_steps=0"]),
    ("- lag", [], ["actuators.time_constant_s=0"]),
    ("- all", ["wind.turbulence", "wind.gusts"],
     ["sensors.noise_scale=0", "estimator.kind=truth", "actuators.delay_steps=0",
      "actuators.time_constant_s=0"]),
    ("turbulence + gusts only", [],
     ["sensors.noise_scale=0", "estimator.kind=truth", "actuators.delay_steps=0",
      "actuators.time_constant_s=0"]),
]

NV = "controller.neural_smc."
SE3 = "controller.se3_tuned."
INDI = "controller.indi."


def knobs(preset):
    """(controller, knob label, value label, --set keys) of section 3; `preset[c]` is the
    `params` of controller c's run as written, whose `ctrl.*` values the scaled knobs scale."""
    out = []
    c = "neural-smc-vehicle"
    p = preset[c]
    for hz in [1.0, 1.5, 2.0, 3.0, 4.0, p["ctrl.correction_filter_hz"], 10.0]:
        out.append((c, "correction_filter.hz", f"{hz:.3g}", [f"{NV}correction_filter.hz={hz!r}"]))
    for tau in [p["ctrl.disturbance_tau_s"], 0.1, 0.2, 0.4, 0.8]:
        out.append((c, "disturbance_tau_s", f"{tau:.3g}", [f"{NV}disturbance_tau_s={tau!r}"]))
    for hz in [1.0, 2.0, 4.0, 10.0]:
        out.append((c, "moment_filter.hz (on)", f"{hz:g}",
                    [f"{NV}moment_filter.enabled=true", f"{NV}moment_filter.hz={hz!r}"]))
    for pf in [0.575, 1.0, 2.0, 4.0]:
        out.append((c, "estimate_smoothing.per_fix", f"{pf:g}", [f"{NV}estimate_smoothing.per_fix={pf!r}"]))
    for hz in [1.0, p["ctrl.incremental_moments_filter_hz"], 5.0]:
        out.append((c, "incremental_moments.filter_hz", f"{hz:.3g}",
                    [f"{NV}incremental_moments.filter_hz={hz!r}"]))
    for sh in [0.0, 0.5, 0.8, p["ctrl.lag_compensation_share"]]:
        out.append((c, "lag_compensation.share", f"{sh:.3g}", [f"{NV}lag_compensation.share={sh!r}"]))
    for f in [0.4, 0.6, 0.8, 1.0, 1.3]:
        k2, k3 = (1 - (1 - p["ctrl.k2_x"]) * f, 1 - (1 - p["ctrl.k3"]) * f)
        out.append((c, "(1-k2), (1-k3) scaled", f"x{f:g}", [f"{NV}k2={k2!r}", f"{NV}k3={k3!r}"]))
    out.append((c, "disturbance_band (on)", "its defaults", [f"{NV}disturbance_band.enabled=true"]))
    for y in [p["ctrl.reaching_rot_yaw"], 0.6, 0.9]:
        rot = f"[{p['ctrl.reaching_rot_roll']!r}, {p['ctrl.reaching_rot_pitch']!r}, {y!r}]"
        out.append((c, "reaching.rot (yaw)", f"{y:.3g}", [f"{NV}reaching.rot={rot}"]))
    c = "se3-tuned"
    p = preset[c]
    for f in [0.4, 0.6, 0.8, 1.0, 1.25, 1.5]:
        out.append((c, "pos_wn, pos_wi scaled", f"x{f:g}",
                    [f"{SE3}pos_wn_rad_s={p['ctrl.pos_wn_rad_s'] * f!r}",
                     f"{SE3}pos_wi_rad_s={p['ctrl.pos_wi_rad_s'] * f!r}"]))
    for f in [0.6, 0.8, 1.0, 1.25]:
        out.append((c, "att_wn scaled", f"x{f:g}", [f"{SE3}att_wn_rad_s={p['ctrl.att_wn_rad_s'] * f!r}"]))
    for li in [0.0, 0.4, p["ctrl.lag_inversion"], 1.0]:
        out.append((c, "lag_inversion", f"{li:.3g}", [f"{SE3}lag_inversion={li!r}"]))
    c = "indi"
    p = preset[c]
    for hz in [2.0, 4.0, 6.0, 8.0, p["ctrl.filter_hz"], 20.0]:
        out.append((c, "filter_hz", f"{hz:.3g}", [f"{INDI}filter_hz={hz!r}"]))
    for f in [0.4, 0.6, 0.8, 1.0, 1.3]:
        out.append((c, "pos_wn scaled", f"x{f:g}", [f"{INDI}pos_wn_rad_s={p['ctrl.pos_wn_rad_s'] * f!r}"]))
    for f in [0.6, 0.8, 1.0]:
        out.append((c, "att_wn scaled", f"x{f:g}", [f"{INDI}att_wn_rad_s={p['ctrl.att_wn_rad_s'] * f!r}"]))
    for li in [0.0, 0.4, p["ctrl.lag_inversion"], 1.0]:
        out.append((c, "lag_inversion", f"{li:.3g}", [f"{INDI}lag_inversion={li!r}"]))
    return out


def pairs(preset):
    """Section 3's grid of `neural-smc-vehicle`: the disturbance filter and the position gains
    together, and near the outdoor hold's frontier also with `incremental_moments.filter_hz`
    and a softer yaw reaching rate."""
    p = preset["neural-smc-vehicle"]
    out = []

    def gains(f):
        return [f"{NV}k2={1 - (1 - p['ctrl.k2_x']) * f!r}", f"{NV}k3={1 - (1 - p['ctrl.k3']) * f!r}"]

    for tau in [0.1, 0.11, 0.12, 0.13, 0.16, 0.2]:
        for f in [0.7, 0.75, 0.8, 0.85, 0.9]:
            out.append((f"disturbance_tau_s {tau:g}, (1-k2), (1-k3) x{f:g}",
                        [f"{NV}disturbance_tau_s={tau!r}"] + gains(f)))
    for tau in [0.11, 0.12]:
        for f in [0.75, 0.8, 0.85]:
            out.append((f"disturbance_tau_s {tau:g}, (1-k2), (1-k3) x{f:g}, incremental_moments.filter_hz 1",
                        [f"{NV}disturbance_tau_s={tau!r}", f"{NV}incremental_moments.filter_hz=1.0"] + gains(f)))
    rot = f"[{p['ctrl.reaching_rot_roll']!r}, {p['ctrl.reaching_rot_pitch']!r}, 0.9]"
    for tau in [0.11, 0.12]:
        for f in [0.8, 0.85]:
            out.append((f"disturbance_tau_s {tau:g}, (1-k2), (1-k3) x{f:g}, incremental_moments.filter_hz 1, "
                        "reaching.rot yaw 0.9",
                        [f"{NV}disturbance_tau_s={tau!r}", f"{NV}incremental_moments.filter_hz=1.0",
                         f"{NV}reaching.rot={rot}"] + gains(f)))
    return out


def scenario_path(name):
    return REPO / "scenarios" / ("suite" if name.startswith("suite") else "train") / f"{name}.toml"


def strip_sections(text, sections):
    """The TOML text without the tables `[s]` / arrays of tables `[[s]]` named in `sections`."""
    if not sections:
        return text
    out, skip = [], False
    for line in text.splitlines():
        m = re.match(r"^\s*\[\[?([^\]]+)\]\]?\s*(#.*)?$", line)
        if m:
            skip = m.group(1).strip() in sections
        if not skip:
            out.append(line)
    return "\n".join(out) + "\n"


class Runner:
    def __init__(self, cli, tmp):
        self.cli, self.tmp, self.n = cli, pathlib.Path(tmp), 0

    def run(self, name, controller, removed=(), sets=(), telemetry=True):
        """Fly `name` with `controller`; its summary, and the CSV's analysis when `telemetry`."""
        self.n += 1
        text = strip_sections(scenario_path(name).read_text(), list(removed))
        if re.search(r"^\s*layout\s*=", text, re.M):
            sys.exit(f"{scenario_path(name)}: sets `layout`; the split here assumes the `+` mixer")
        scen = self.tmp / f"{name}-{self.n}.toml"
        scen.write_text(text)
        out = self.tmp / f"run-{self.n}"
        cmd = [str(self.cli), "run", str(scen), "--controller", controller, "--no-figures",
               "--out", str(out)]
        for s in sets:
            cmd += ["--set", s]
        p = subprocess.run(cmd, capture_output=True, text=True)
        folder = out / name
        # A lost vehicle exits 1 with its summary written (`completed` false).
        if p.returncode not in (0, 1) or not (folder / "summary.json").exists():
            sys.exit(f"{' '.join(cmd)}: {p.stderr.strip() or p.stdout.strip()}")
        summary = json.loads((folder / "summary.json").read_text())
        if telemetry and summary["completed"]:
            summary["telemetry"] = analyse(folder / "timeseries.csv", summary)
        shutil.rmtree(out)
        scen.unlink()
        return summary


def rows(path):
    with open(path, newline="") as f:
        r = csv.reader(f)
        head = next(r)
        ix = {k: i for i, k in enumerate(head)}
        for line in r:
            yield {k: float(line[i]) for k, i in ix.items() if i < len(line) and k in WANTED}


WANTED = {"t", "phi", "theta", "psi", "x", "y", "z", "u", "v", "w", "x_ref", "y_ref", "z_ref",
          "T1", "T2", "T3", "T4", "wind_x", "wind_y", "wind_z", "wind_u", "wind_v", "wind_w",
          *(f"flap_d{a}{i}" for a in "uv" for i in range(1, 5))}


def aero(r, prm):
    """Body-axes aerodynamic force and its moment about the centre of mass (drag + flapping)."""
    f = [0.0, 0.0, 0.0]
    if prm.get("drag", 0) > 0:
        vg = [r["wind_u"] - r["u"], r["wind_v"] - r["v"], r["wind_w"] - r["w"]]
        n = math.sqrt(sum(c * c for c in vg))
        f = [prm["cd"] * n * c for c in vg]
    m = [0.0, 0.0, 0.0]
    if prm.get("flapping", 0) > 0:
        sa = math.sin(math.radians(prm["flap_angle_deg"]))
        L, d = prm["arm"], prm["rotor_height"]
        pos = [(L, 0.0, d), (-L, 0.0, d), (0.0, L, d), (0.0, -L, d)]
        for i in range(4):
            t = r[f"T{i + 1}"]
            fi = (t * sa * r[f"flap_du{i + 1}"], t * sa * r[f"flap_dv{i + 1}"], 0.0)
            f[0] += fi[0]
            f[1] += fi[1]
            px, py, pz = pos[i]
            m[0] += py * fi[2] - pz * fi[1]
            m[1] += pz * fi[0] - px * fi[2]
            m[2] += px * fi[1] - py * fi[0]
    return f, m


def unmix(prm, thrust, roll, pitch, yaw):
    """Eq. (5)'s inverse on the `+` layout: the four thrusts of a wrench (N, N m)."""
    c, y = thrust / 4, yaw / (4 * prm["k_s"])
    p, r = pitch / (2 * prm["arm"]), roll / (2 * prm["arm"])
    return (c + y - p, c + y + p, c - y + r, c - y - r)


def analyse(path, s):
    """The step's split, the aerodynamic force's change and the ideal loop's input."""
    prm, settle = s["params"], s["settle_s"]
    prev = None
    n = 0
    tot = coll = diff = yaw = rp = sq = sq_c = sq_y = sq_rp = 0.0
    df_z = df_xy = exact = 0.0
    f_in, prev_f = [], None
    for r in rows(path):
        T = [r[f"T{i}"] for i in range(1, 5)]
        f, m = aero(r, prm)
        if prev is not None and r["t"] + 1e-9 >= settle:
            dT = [a - b for a, b in zip(T, prev)]
            dc = sum(dT) / 4
            dy = (dT[0] + dT[1] - dT[2] - dT[3]) / 4
            dp = (dT[1] - dT[0]) / 2
            dr = (dT[2] - dT[3]) / 2
            tot += sum(abs(x) for x in dT) / 4
            coll += abs(dc)
            diff += sum(abs(x - dc) for x in dT) / 4
            yaw += abs(dy)
            rp += (abs(dp) + abs(dr)) / 2
            sq += sum(x * x for x in dT)
            sq_c += 4 * dc * dc
            sq_y += 4 * dy * dy
            sq_rp += 2 * dp * dp + 2 * dr * dr
            pf, pm = prev_f
            df_z += abs(f[2] - pf[2])
            df_xy += math.hypot(f[0] - pf[0], f[1] - pf[1])
            # The thrust change that cancels the change of the body-z force and of the moment,
            # through the inverse of eq. (5) (its overall sign leaves the mean |dT_i| as it is).
            wrench = (f[2] - pf[2], m[0] - pm[0], m[1] - pm[1], m[2] - pm[2])
            exact += sum(abs(x) for x in unmix(prm, *wrench)) / 4
            n += 1
        if r["t"] + 1e-9 >= settle:
            f_in.append(([r["wind_x"], r["wind_y"], r["wind_z"]], [r["x_ref"], r["y_ref"], r["z_ref"]]))
        prev, prev_f = T, (f, m)
    if n == 0:
        sys.exit(f"{path}: no period after settle_s = {settle} s")
    share = (lambda x: x / sq) if sq > 0 else (lambda x: float("nan"))
    return {
        "step": tot / n, "coll": coll / n, "diff": diff / n, "yaw": yaw / n, "rp": rp / n,
        "coll_share": share(sq_c), "yaw_share": share(sq_y), "rp_share": share(sq_rp),
        "dfz": df_z / n, "dfxy": df_xy / n, "floor_exact": exact / n, "drive": f_in,
    }


# The ideal loop's attitude natural frequency (rad/s), which bounds its position ones, `WNS`.
WA = 15.0
WNS = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]
# The feed-forward low-passes of the ideal loop's second table (Hz).
FF_HZ = [0.5, 1.0, 2.0, 4.0, 8.0]
# Periods the ideal loop flies before it is scored (its start is no steady flight).
WARMUP = 100


def ideal_loop(drive, prm, wn, wa=WA, zeta=0.7, ff_hz=None):
    """A delay-free, lag-free, noise-free cascade per inertial axis on the run's wind and path.

    `drive` holds per period the inertial wind and the reference position of a run. The ideal vehicle flies the path's acceleration forward exactly and meets
    the aerodynamic force of its own air-relative velocity (drag `Cd |V_G| V_G`, flapping
    `T sin(a) sat(V_G,xy / V_s)`, tilt neglected) with a PID position loop (`kp = wn^2`,
    `kd = 2 zeta wn`, `ki = 0.3 wn^3`, the integrator started on the first period's force), the
    collective making the vertical command at once, the tilt following the horizontal one
    through a second-order attitude loop of natural frequency `wa` with the path's tilt rate and
    acceleration fed forward (its angular acceleration held over each period, made by the
    roll/pitch rotor pairs), scored after its first `WARMUP` periods and
    before its last three (where the path's differences are one-sided): `drive` starts at the
    run's `settle_s`, so its window starts `WARMUP` periods later than the run's RMSE window.
    The error obeys `e'' = (f - u) / m` for the loop's command `u`: the thrust supplies
    `m aref - u` (the horizontal part by the tilt, `th = (m aref - u) / (m g)`). Returns the
    position RMSE (m) and the per-rotor thrust step (N): the mean |dT_i| of the rotor thrusts
    (eq. 5's inverse of the collective and the roll/pitch moments), and its parts, the
    collective's alone and the moments' alone.

    With `ff_hz`, the loop also cancels the force it measured one period earlier (less the
    mean-wind model) through two first-order low-passes at `ff_hz` (an INDI-like feed-forward
    of the measured disturbance)."""
    ts, m, g, L = prm["ts"], prm["mass_nominal"], prm["gravity"], prm["arm"]
    # Axis a = 0 (inertial x) tilts about body y (pitch), a = 1 about body x (roll).
    J = [prm["inertia_2"], prm["inertia_1"]]
    cd = prm["cd"] if prm.get("drag", 0) > 0 else 0.0
    sa = math.sin(math.radians(prm["flap_angle_deg"])) if prm.get("flapping", 0) > 0 else 0.0
    vs = prm.get("flap_saturation_m_s", 5.0)
    kp, kd, ki = wn * wn, 2 * zeta * wn, 0.3 * wn ** 3
    n = len(drive)
    if n < WARMUP + 5:
        sys.exit(f"ideal_loop: {n} periods after settle_s, fewer than WARMUP + 5 = {WARMUP + 5}")
    pos = [d[1] for d in drive]
    vref = [[(pos[min(k + 1, n - 1)][i] - pos[max(k - 1, 0)][i]) / (ts * (min(k + 1, n - 1) - max(k - 1, 0)))
             for i in range(3)] for k in range(n)]
    aref = [[(vref[min(k + 1, n - 1)][i] - vref[max(k - 1, 0)][i]) / (ts * (min(k + 1, n - 1) - max(k - 1, 0)))
             for i in range(3)] for k in range(n)]

    # The ideal vehicle's own total thrust, what its rotors' flapping scales with.
    thrust = [m * math.sqrt(aref[k][0] ** 2 + aref[k][1] ** 2 + (g + aref[k][2]) ** 2) for k in range(n)]

    def force(w, k, ve):
        vg = [w[i] - vref[k][i] - ve[i] for i in range(3)]
        nv = math.sqrt(sum(c * c for c in vg))
        f = [cd * nv * c for c in vg]
        for i in range(2):
            f[i] += thrust[k] * sa * max(-1.0, min(1.0, vg[i] / vs))
        return f

    # What a model of the mean wind predicts on the path is fed forward (tilt and collective):
    # the loop's feedback is left with the turbulence and the gusts, and what the vehicle's own
    # error does to the force.
    d = math.radians(prm.get("wind_mean_dir_deg", 0.0))
    w_mean = [prm.get("wind_mean_speed_m_s", 0.0) * math.cos(d),
              prm.get("wind_mean_speed_m_s", 0.0) * math.sin(d), 0.0]
    zero = [0.0] * 3
    f_ff = [force(w_mean, k, zero) for k in range(n)]
    tilt_ff = [[(m * aref[k][a] - f_ff[k][a]) / (m * g) for a in range(2)] for k in range(n)]

    e, v = [0.0] * 3, [0.0] * 3
    xi = [(a - b) / (m * ki) for a, b in zip(force(drive[0][0], 0, v), f_ff[0])]
    th = list(tilt_ff[0])
    om = [(tilt_ff[1][a] - tilt_ff[0][a]) / ts for a in range(2)]
    err2 = tot = coll = diff = 0.0
    last_z = last_mom = None
    b = 1 - math.exp(-2 * math.pi * ff_hz * ts) if ff_hz else 0.0
    lp1, lp2, last_f = [0.0] * 3, [0.0] * 3, None
    for k in range(n):
        f = force(drive[k][0], k, v)
        if last_f is not None and ff_hz:
            for i in range(3):
                lp1[i] += b * (last_f[i] - f_ff[k - 1][i] - lp1[i])
                lp2[i] += b * (lp1[i] - lp2[i])
        last_f = f
        u = [m * (kp * e[i] + kd * v[i] + ki * xi[i]) + f_ff[k][i] + lp2[i] for i in range(3)]
        # The feed-forward tilt's rate and acceleration are fed forward too (the reference's
        # jerk and snap, as the controllers here do); the feedback's tilt goes through the loop.
        ff = [tilt_ff[min(max(j, 0), n - 1)] for j in (k - 1, k, k + 1)]
        alpha = [(ff[2][a] - 2 * ff[1][a] + ff[0][a]) / (ts * ts)
                 + wa * wa * ((m * aref[k][a] - u[a]) / (m * g) - th[a])
                 + 2 * zeta * wa * ((ff[2][a] - ff[0][a]) / (2 * ts) - om[a]) for a in range(2)]
        mom = [J[a] * alpha[a] for a in range(2)]
        z = m * aref[k][2] - u[2]
        if last_z is not None and WARMUP < k < n - 3:
            dc, dp, dr = (z - last_z) / 4, (mom[0] - last_mom[0]) / (2 * L), (mom[1] - last_mom[1]) / (2 * L)
            tot += (abs(dc - dp) + abs(dc + dp) + abs(dc + dr) + abs(dc - dr)) / 4
            coll += abs(dc)
            diff += (abs(dp) + abs(dr)) / 2
        last_z, last_mom = z, mom
        # The thrust's force beyond the path's own `m aref` (horizontal: the tilt).
        applied = [m * g * th[0], m * g * th[1], z]
        for i in range(3):
            acc = (f[i] + applied[i] - m * aref[k][i]) / m
            xi[i] += e[i] * ts
            e[i] += v[i] * ts + 0.5 * acc * ts * ts
            v[i] += acc * ts
        for a in range(2):
            th[a] += om[a] * ts + 0.5 * alpha[a] * ts * ts
            om[a] += alpha[a] * ts
        if WARMUP <= k < n - 3:
            err2 += sum(c * c for c in e)
    k = n - 4 - WARMUP
    return math.sqrt(err2 / (k + 1)), tot / k, coll / k, diff / k


def f3(x):
    return "n/a" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.3f}"


def mm(x):
    return f"{x * 1000:.1f}"


def has_section(name, section):
    return any(re.match(rf"^\s*\[\[?{re.escape(section)}\]\]?", l)
               for l in scenario_path(name).read_text().splitlines())


def section1(run):
    out = ["### 1. Decomposition", "",
           "RMSE in mm, steps in N per rotor and period; coll. / diff.: the step the collective / "
           "the moments alone make; c / y / rp %: the shares of the mean squared step of the "
           "collective, the yaw moment and the roll/pitch pairs (n/a with every source removed, "
           "where there is next to no step to share).", ""]
    base, dec = {}, {}
    for name in SUITE + TRAIN:
        out += [f"`{name}`", "",
                "| source removed | " + " | ".join(
                    f"{SHORT[c]} RMSE | {SHORT[c]} step | coll. | diff. | c / y / rp %" for c in CONTROLLERS) + " |",
                "| --- |" + " ---: |" * (5 * len(CONTROLLERS))]
        for label, removed, sets in SOURCES:
            if label == "- gusts" and not has_section(name, "wind.gusts"):
                continue
            if label == "- turbulence" and not has_section(name, "wind.turbulence"):
                continue
            if label in ("- delay", "- lag") and not has_section(name, "actuators"):
                continue
            cells = []
            for c in CONTROLLERS:
                s = run.run(name, c, removed, sets)
                dec[(name, label, c)] = s
                if not s["completed"]:
                    if label == "as written":
                        sys.exit(f"{name}: {c} is lost as written; the sections below compare "
                                 "against each controller's run as written")
                    cells += ["lost"] + ["n/a"] * 4
                    continue
                t = s["telemetry"]
                if abs(t["step"] - s["thrust_step_mean_n"]) > 1e-9:
                    sys.exit(f"{name}, {c}, {label}: the CSV's step {t['step']!r} is not the "
                             f"summary's thrust_step_mean_n {s['thrust_step_mean_n']!r}")
                if label == "as written":
                    base[(name, c)] = s
                shares = ("n/a" if label == "- all" or math.isnan(t["coll_share"]) else
                          " / ".join(f"{100 * t[k]:.0f}" for k in ("coll_share", "yaw_share", "rp_share")))
                cells += [mm(s["pos_rmse_m"]), f3(t["step"]), f3(t["coll"]), f3(t["diff"]), shares]
            out.append(f"| {label} | " + " | ".join(cells) + " |")
        out.append("")
    return out, base, dec


def section2(base):
    out = ["### 2. The disturbance's own change, and an ideal loop's cost", "",
           "Per period, from each controller's own run as written: mean |dF_z| and |dF_xy| of the "
           "aerodynamic force (body axes, N), and the per-rotor step that cancelling that change "
           "exactly takes: the mean |dT_i| of the rotor thrusts that eq. (5)'s inverse gives for "
           "the change of the body-z force and of the moment (roll, pitch and the flapping's yaw "
           "moment, dM_z / (4 kS)).", "",
           "| scenario | controller | \\|dF_z\\| | \\|dF_xy\\| | exact-cancel step | its step as flown |",
           "| --- | --- | ---: | ---: | ---: | ---: |"]
    for name in SUITE + TRAIN:
        for c in CONTROLLERS:
            t = base[(name, c)]["telemetry"]
            out.append(f"| `{name}` | {SHORT[c]} | {f3(t['dfz'])} | {f3(t['dfxy'])} | "
                       f"{f3(t['floor_exact'])} | {f3(t['step'])} |")
    out += ["", "The ideal loop (`ideal_loop`: delay-free, lag-free, noise-free PID position loop "
            f"of natural frequency wn per axis, attitude loop at {WA:g} rad/s, the mean wind on the path "
            "fed forward) on the wind of `se3-tuned`'s run as written: RMSE in mm (from "
            f"{WARMUP} periods after `settle_s`) and the step it needs (N: the mean |dT_i| of the "
            "rotors, and the collective's and the moments' parts alone).", "",
            "| scenario | wn (rad/s) | RMSE | step | coll. | diff. |",
            "| --- | ---: | ---: | ---: | ---: | ---: |"]
    for name in SUITE + TRAIN:
        s = base[(name, "se3-tuned")]
        for wn in WNS:
            rmse, step, coll, diff = ideal_loop(s["telemetry"]["drive"], s["params"], wn)
            out.append(f"| `{name}` | {wn:g} | {mm(rmse)} | {f3(step)} | {f3(coll)} | {f3(diff)} |")
    out += ["", "The same ideal loop at wn = 3 rad/s with the measured force fed forward "
            "(`ff_hz`: the low-pass on it):", "",
            "| scenario | ff_hz (Hz) | RMSE | step | coll. | diff. |",
            "| --- | ---: | ---: | ---: | ---: | ---: |"]
    for name in SUITE + TRAIN:
        s = base[(name, "se3-tuned")]
        for hz in FF_HZ:
            rmse, step, coll, diff = ideal_loop(s["telemetry"]["drive"], s["params"], 3.0, ff_hz=hz)
            out.append(f"| `{name}` | {hz:g} | {mm(rmse)} | {f3(step)} | {f3(coll)} | {f3(diff)} |")
    out += ["", "The ideal loop's step at each controller's RMSE as flown (wn found by bisection; "
            f"RMSE in mm, step in N; n/a where no wn of {WNS[0]:g}-{WNS[-1]:g} rad/s reaches it):", "",
            "| scenario | " + " | ".join(f"{SHORT[c]} RMSE | ideal step there | {SHORT[c]} step"
                                         for c in CONTROLLERS) + " |",
            "| --- |" + " ---: |" * (3 * len(CONTROLLERS))]
    for name in SUITE + TRAIN:
        s = base[(name, "se3-tuned")]
        cells = []
        for c in CONTROLLERS:
            b = base[(name, c)]
            wn = wn_at(s["telemetry"]["drive"], s["params"], b["pos_rmse_m"])
            step = ideal_loop(s["telemetry"]["drive"], s["params"], wn)[1] if wn else None
            cells += [mm(b["pos_rmse_m"]), f3(step), f3(b["thrust_step_mean_n"])]
        out.append(f"| `{name}` | " + " | ".join(cells) + " |")
    out.append("")
    return out


def wn_at(drive, prm, rmse):
    """The ideal loop's natural frequency at which it holds `rmse` (None outside WNS' range)."""
    lo, hi = WNS[0], WNS[-1]
    if not ideal_loop(drive, prm, hi)[0] <= rmse <= ideal_loop(drive, prm, lo)[0]:
        return None
    for _ in range(30):
        mid = math.sqrt(lo * hi)
        if ideal_loop(drive, prm, mid)[0] > rmse:
            lo = mid
        else:
            hi = mid
    return math.sqrt(lo * hi)


def section3(run, base):
    out = ["### 3. Knobs", "",
           "RMSE in mm, its ratio to `se3-tuned` as written on the same scenario, the step (N); "
           f"**bold**: step <= {LIMIT_N:.2f} N at ratio <= 1.0. The scaled knobs scale the "
           "preset's own values (x1: as written).", ""]
    best, found = [], {}
    for name in SUITE + TRAIN:
        ref = base[(name, "se3-tuned")]["pos_rmse_m"]
        preset = {c: base[(name, c)]["params"] for c in CONTROLLERS}
        out += [f"`{name}` (`se3-tuned` as written: {mm(ref)} mm)", "",
                "| controller | knob | value | RMSE | ratio | step |", "| --- | --- | --- | ---: | ---: | ---: |"]
        points = {c: [] for c in CONTROLLERS}
        grid = [(c, k, v, sets) for c, k, v, sets in knobs(preset)]
        grid += [("neural-smc-vehicle", "together", v, sets) for v, sets in pairs(preset)]
        for c, knob, val, sets in grid:
            s = run.run(name, c, sets=sets, telemetry=False)
            ok = s["completed"]
            ratio = s["pos_rmse_m"] / ref if ok else None
            step = s["thrust_step_mean_n"] if ok else None
            cell = [mm(s["pos_rmse_m"]), f"{ratio:.2f}", f3(step)] if ok else ["lost", "n/a", "n/a"]
            if ok and step <= LIMIT_N and ratio <= 1.0 + 1e-9:
                cell = [f"**{x}**" for x in cell]
            label = f"`{knob}` {val}" if knob != "together" else val
            found[(name, c, label)] = (ratio, step)
            if ok:
                points[c].append((ratio, step, label))
            out.append(f"| {SHORT[c]} | {'`' + knob + '`' if knob != 'together' else knob} | {val} | "
                       + " | ".join(cell) + " |")
        out.append("")
        for c in CONTROLLERS:
            fast = [p for p in points[c] if p[0] <= 1.0 + 1e-9]
            soft = [p for p in points[c] if p[1] <= LIMIT_N]
            low = min(fast, key=lambda p: p[1]) if fast else None
            good = min(soft, key=lambda p: p[0]) if soft else None
            best.append(f"| `{name}` | {SHORT[c]} | "
                        + (f"{low[1]:.4f} at {low[0]:.3f} ({low[2]})" if low else "none") + " | "
                        + (f"{good[0]:.3f} at {good[1]:.4f} ({good[2]})" if good else "none") + " |")
    out += ["Per controller, along these knobs: the lowest step at ratio <= 1.0, and the lowest "
            f"ratio at step <= {LIMIT_N:.2f} N.", "",
            f"| scenario | controller | lowest step (N) at ratio <= 1.0 | lowest ratio at step <= {LIMIT_N:.2f} N |",
            "| --- | --- | --- | --- |"] + best + [""]
    return out, found


def findings(base, dec, found):
    """One generated paragraph per suite scenario: the numbers the note's conclusions rest on."""
    out = ["### What the tables say", ""]
    labels = [l for l, _, _ in SOURCES]
    single = [l for l in labels if l.startswith("- ") and l != "- all"]
    for name in SUITE:
        ref = base[(name, "se3-tuned")]
        fly = {c: base[(name, c)] for c in CONTROLLERS}
        txt = [f"**`{name}`.** As written: " + "; ".join(
            f"{SHORT[c]} {f3(fly[c]['thrust_step_mean_n'])} N at {mm(fly[c]['pos_rmse_m'])} mm "
            f"(of the mean squared step the roll/pitch pairs {100 * fly[c]['telemetry']['rp_share']:.0f} %, "
            f"the yaw moment {100 * fly[c]['telemetry']['yaw_share']:.0f} %, the collective "
            f"{100 * fly[c]['telemetry']['coll_share']:.0f} %; alone, the collective would make "
            f"{f3(fly[c]['telemetry']['coll'])} N, the yaw moment {f3(fly[c]['telemetry']['yaw'])} N, "
            f"the roll/pitch pairs {f3(fly[c]['telemetry']['rp'])} N)" for c in CONTROLLERS) + "."]
        for c in CONTROLLERS:
            runs = {l: dec.get((name, l, c)) for l in labels}
            runs = {l: r for l, r in runs.items() if r is not None and r["completed"]}
            kept = [l for l in single if l in runs]
            if not kept:
                txt.append(f"{SHORT[c]}: lost with every single source removed.")
                continue
            drop = min(kept, key=lambda l: runs[l]["thrust_step_mean_n"])
            only = runs.get("turbulence + gusts only")
            noturb = runs.get("- turbulence")

            def at(r):
                return (f"{f3(r['thrust_step_mean_n'])} N at {mm(r['pos_rmse_m'])} mm" if r is not None
                        else "lost or not flown")
            txt.append(f"{SHORT[c]}: one source removed at a time, the step falls most without "
                       f"the {drop[2:]} (to {at(runs[drop])})"
                       + ("" if drop == "- turbulence" else f"; without the turbulence it is {at(noturb)}")
                       + f"; with the turbulence and gusts alone (no noise, the truth, no delay, no lag) "
                       f"{at(only)}.")
        t = ref["telemetry"]
        ideal = []
        for c in ["se3-tuned", "neural-smc-vehicle"]:
            wn = wn_at(t["drive"], ref["params"], fly[c]["pos_rmse_m"])
            if wn:
                ideal.append(f"{SHORT[c]}'s {mm(fly[c]['pos_rmse_m'])} mm at "
                             f"{f3(ideal_loop(t['drive'], ref['params'], wn)[1])} N")
        txt.append(f"Cancelling the aerodynamic force's change per period exactly takes "
                   f"{f3(t['floor_exact'])} N per rotor; the ideal loop holds "
                   + (" and ".join(ideal) if ideal else "neither se3-tuned's nor nv's RMSE in its range") + ".")
        # The ideal loop against a real law given perfect information: is it a fair reference?
        check = []
        for c in CONTROLLERS:
            only = dec.get((name, "turbulence + gusts only", c))
            if only is None or not only["completed"]:
                continue
            wn = wn_at(t["drive"], ref["params"], only["pos_rmse_m"])
            if wn:
                check.append(f"{SHORT[c]} {f3(only['thrust_step_mean_n'])} N at {mm(only['pos_rmse_m'])} mm "
                             f"(ideal loop {f3(ideal_loop(t['drive'], ref['params'], wn)[1])} N)")
        if check:
            txt.append("With the turbulence and gusts alone: " + "; ".join(check) + ".")
        for c in CONTROLLERS:
            pts = [(v, k[2]) for k, v in found.items() if k[0] == name and k[1] == c and v[0] is not None]
            fast = [p for p in pts if p[0][0] <= 1.0 + 1e-9]
            soft = [p for p in pts if p[0][1] <= LIMIT_N]
            both = [p for p in fast if p[0][1] <= LIMIT_N]
            low = min(fast, key=lambda p: p[0][1]) if fast else None
            good = min(soft, key=lambda p: p[0][0]) if soft else None
            line = f"{SHORT[c]} along the knobs: "
            line += (f"lowest step at ratio <= 1.0 {low[0][1]:.4f} N ({low[1]}, ratio {low[0][0]:.3f})"
                     if low else "no point at ratio <= 1.0")
            line += "; " + (f"lowest ratio at <= {LIMIT_N:.2f} N {good[0][0]:.3f} ({good[1]}, "
                            f"{good[0][1]:.4f} N)" if good else f"no point at <= {LIMIT_N:.2f} N")
            line += f"; {len(both)} of {len(pts)} points meet both."
            txt.append(line)
            if c == "neural-smc-vehicle" and (both or good):
                pick = min(both, key=lambda p: p[0][0]) if both else good
                on = []
                for tr in TRAIN:
                    v = found.get((tr, c, pick[1]))
                    if v and v[0] is not None:
                        on.append(f"`{tr}` ratio {v[0]:.3f} at {v[1]:.4f} N")
                    else:
                        on.append(f"`{tr}` lost")
                txt.append(f"That nv point ({pick[1]}) on the training set: " + "; ".join(on) + ".")
        out += [" ".join(txt), ""]
    return out


def write_block(path, cmd, body):
    """Replace the page's ``measure:thrust-step`` block with `body`, stamped with the command
    and the commit (the runs are seeded: the numbers are the tree's, not the machine's)."""
    lines, i, j = page.check_block(path, "thrust-step")
    stamp = [f"<!-- Generated by `{cmd}`; do not edit. -->", "",
             f"Flown with `neuroquad run` at commit `{page.commit()}` (seeded runs: the numbers "
             "depend on the tree, not on the machine). In the tables, nv is "
             "`neural-smc-vehicle`, the default.", ""]
    new = lines[: i + 1] + stamp + body.rstrip("\n").splitlines() + lines[j:]
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text("\n".join(new) + "\n")
    tmp.replace(path)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cli", help="the neuroquad binary (default: target/release's)")
    ap.add_argument("--page", help="also write the tables into this page's measure:thrust-step block")
    ap.add_argument("--json", help="also write every run's summary (and its analysis) to this file")
    a = ap.parse_args()
    cli = page.find_cli(a.cli)
    if cli is None:
        sys.exit("no neuroquad binary: cargo build --release -p neuroquad, or --cli PATH")
    if a.page:
        page.check_block(a.page, "thrust-step")
    with tempfile.TemporaryDirectory(prefix="thrust-floor-") as tmp:
        run = Runner(cli, tmp)
        s1, base, dec = section1(run)
        s3, found = section3(run, base)
        if a.json:
            runs = {" | ".join(k): {x: y for x, y in v.items() if x != "telemetry"}
                    | {"telemetry": {x: y for x, y in v.get("telemetry", {}).items() if x != "drive"}}
                    for k, v in dec.items()}
            knob = {" | ".join(k): {"ratio": v[0], "step": v[1]} for k, v in found.items()}
            pathlib.Path(a.json).write_text(json.dumps({"sources": runs, "knobs": knob}, indent=1) + "\n")
        s2 = section2(base)
        s0 = findings(base, dec, found)
    body = "\n".join(s0 + s1 + s2 + s3)
    print(body)
    if a.page:
        cmd = "python3 python/bench/thrust_floor.py" + (f" --cli {a.cli}" if a.cli else "") + f" --page {a.page}"
        write_block(pathlib.Path(a.page), cmd, body)


if __name__ == "__main__":
    main()
