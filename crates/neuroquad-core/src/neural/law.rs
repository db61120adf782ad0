//! Steps 2-6 of the paper's law at step k (Fig. 4): block C at `k` and `k+1` (eq. 17) with
//! the velocity references in inertial axes, the red boxes (the roll/pitch references for
//! `k+1` and `k+2`, look-ahead or held, eqs. 18-20), block A at `k` and `k+1` (eq. 10), the
//! rotational sliding mode of block B (eqs. 21-22) and block D's actuated row (eqs. 20, 23),
//! each saturated; the deviations and options are documented on [`super`].

use crate::real::{self, Real};

use super::{AngleLaw, NeuralSmc};
use crate::block::{
    attitude_error, b1_inverse, held_tilt, pitch_off_singularity, rotational_pseudo_control,
    shape_moving_reference, shape_reference, tilt_for_specific_force, tilt_in_cone,
    translational_pseudo_control,
};
use crate::controller::ControlError;
use crate::model::rotation_body_to_inertial;
use crate::reference::RefPoint;
use crate::rhonn::{SpeedTerms, Weights};
use crate::smc::{saturate, saturate_scalar};
use crate::state::{State, Wrench};
use nalgebra::Vector3;

impl NeuralSmc {
    /// Steps 2-6 of the paper's law (block control and sliding modes) at the state `x`, which is
    /// the measured `x_k` or, with delay compensation, the prediction `x̂_{k+D}` (`predicted`):
    /// the wrench to deliver over the period that starts there; its signals into `self.tel`.
    /// `own` is the drift at `x`: the identifier's once `warm`, the nominal model's before.
    #[inline(never)]
    pub(super) fn law(
        &mut self,
        x: &State,
        predicted: bool,
        own: &crate::rhonn::Drift,
        warm: bool,
        ctl_weights: &Weights,
        window: &[RefPoint; 3],
    ) -> Result<Wrench, ControlError> {
        let p = self.params;
        let ts = p.ts;
        let g = p.gravity;
        let gains = self.config.gains;
        let k2 = Vector3::from(gains.k2);
        let ctl_weights = *ctl_weights;
        let (r0, r1, r2) = (&window[0], &window[1], &window[2]);
        // While not warm, `own` is the nominal model's (rate-carry, learned terms zero),
        // whatever the structure.
        let drift = own;
        // `f4` of eq. (15) as the law uses it (the learned part low-passed below).
        let mut f4 = drift.velocity;
        // The learned velocity terms the control law uses, low-passed (the identifier keeps
        // the raw ones): with noisy measurements they carry each step's noise.
        let learned = Vector3::new(
            ctl_weights.velocity[0] * drift.terms.velocity(0),
            ctl_weights.velocity[1] * drift.terms.velocity(1),
            ctl_weights.velocity[2] * drift.terms.velocity(2),
        );
        // With the measured disturbance (vehicle option) the filter follows it instead: the
        // speed terms keep their part, the measurement stands for the rest.
        // With `aero_split` the split's model is taken out at the period measured instead (it
        // is put back at the law's state below).
        let split = self.aero_split_active(warm);
        let source = match (self.imu_dist, self.aero_meas) {
            (Some(d), Some(m)) if split => d - m,
            (Some(d), _) if warm => d - self.ident.net.speed_part(&drift.speed, &ctl_weights),
            _ => learned,
        };
        if warm {
            let tau = self.config.disturbance_tau_s;
            let alpha = if tau > 0.0 {
                1.0 - real::exp(-ts / tau)
            } else {
                1.0
            };
            let lp = match self.learned_lp {
                Some(prev) if prev.iter().all(|v| v.is_finite()) => prev + (source - prev) * alpha,
                _ => source,
            };
            self.learned_lp = Some(lp);
            // With `disturbance_band` the law rejects a slower low-pass of it, kept within
            // the band of it on each axis (the delay prediction keeps the fast one).
            let used = if self.config.disturbance_band {
                let a = 1.0 - real::exp(-ts / self.config.disturbance_band_tau_s);
                let b = self.config.disturbance_band_m_s2 * ts;
                let mut slow = match self.learned_band {
                    Some(prev) if prev.iter().all(|v| v.is_finite()) => prev + (lp - prev) * a,
                    _ => lp,
                };
                // Not clamped when not finite (`clamp` sends NaN to the lower bound).
                if slow.iter().chain(lp.iter()).all(|v| v.is_finite()) {
                    for i in 0..3 {
                        slow[i] = crate::math::clamp(slow[i], lp[i] - b, lp[i] + b);
                    }
                }
                self.learned_band = Some(slow);
                slow
            } else {
                lp
            };
            f4 += used - learned;
            if split {
                f4 += self.aero_drag(&x.velocity_body());
            }
        }
        let used = if self.config.disturbance_band {
            self.learned_band
        } else {
            self.learned_lp
        };
        let learned = used.filter(|_| warm).unwrap_or(learned);
        let t = &drift.table;

        // What k+1 holds whatever u_k is: attitude and position (rows 1-3, 7-9 of Table I).
        let att = x.attitude();
        let att_next = t.attitude + t.b1 * x.rates();
        let pos_next = t.position + t.b3 * x.velocity_body();
        let rot = rotation_body_to_inertial(x.phi, x.theta, x.psi);
        let rot_next = rotation_body_to_inertial(att_next.x, att_next.y, att_next.z);
        let vel_i = rot * x.velocity_body();

        // 2. Block C at k and k+1 (eq. 17); velocity references in inertial axes.
        let (acc0, acc1) = if self.config.zoh_correction {
            ((r0.acc + r1.acc) * 0.5, (r1.acc + r2.acc) * 0.5)
        } else {
            (Vector3::zeros(), Vector3::zeros())
        };
        // With `position_error_limit` the feedback acts on the error saturated in norm:
        // `−f3 + K2 z3 = (p_r,k+1 − p_r,k) − (1 − K2) z3`, so only `z3` is replaced and the
        // path's own velocity stays.
        // With `braking_limit` the horizontal request `(1 − K2) z3 / Ts` is then capped at
        // `sqrt(2 a |z3|)` along the error: the speed from which a deceleration `a` stops
        // within the error, so a large error never asks for more than the vehicle can brake.
        let limit = |z: Vector3<Real>, f: Vector3<Real>| {
            let n = z.norm();
            let l = self.config.position_error_limit_m;
            let mut changed = self.config.position_error_limit && n > l && n.is_finite();
            let mut zs = if changed { z * (l / n) } else { z };
            if self.config.braking_limit {
                let req = real::hypot((1.0 - k2.x) * zs.x, (1.0 - k2.y) * zs.y) / ts;
                let cap =
                    real::sqrt(2.0 * self.config.braking_limit_m_s2 * real::hypot(zs.x, zs.y));
                if req > cap && req.is_finite() {
                    let s = cap / req;
                    zs = Vector3::new(zs.x * s, zs.y * s, zs.z);
                    changed = true;
                }
            }
            // Unchanged, `f` is kept as it is (`f − z + z` need not round back to it).
            if changed {
                (zs, f - z + zs)
            } else {
                (z, f)
            }
        };
        let z3 = x.position() - r0.pos;
        let (z3c, f3c) = limit(z3, x.position() - r1.pos);
        let vr_now = (-f3c + k2.component_mul(&z3c)) / ts - acc0 * (0.5 * ts);
        let x4r = translational_pseudo_control(ts, &rot, &f3c, &z3c, &gains.k2)
            - rot.transpose() * acc0 * (0.5 * ts);
        let z4 = x.velocity_body() - x4r;
        let (z3_next, f3_next) = limit(pos_next - r1.pos, pos_next - r2.pos);
        let vr_next = (-f3_next + k2.component_mul(&z3_next)) / ts - acc1 * (0.5 * ts);

        // 3. Red boxes: roll/pitch references for k+1 and k+2.
        let learned_h = [learned.x, learned.y];
        let tilt_max = self.config.tilt_max_rad;
        let (tilt1, tilt2) = match self.config.angle_law {
            AngleLaw::HeldOneStep => {
                let x4r_next = rot_next.transpose() * vr_next;
                let mut speed = self.ident.net.speed_part(&drift.speed, &ctl_weights);
                if split {
                    speed += self.aero_drag(&x.velocity_body());
                }
                let learned_h = [learned_h[0] + speed.x, learned_h[1] + speed.y];
                let tilt = held_tilt(
                    ts,
                    g,
                    gains.k3,
                    x.theta,
                    &x4r_next,
                    &x4r,
                    &x.velocity_body(),
                    &x.rates(),
                    learned_h,
                    tilt_max,
                );
                (tilt, tilt)
            }
            AngleLaw::LookAhead => {
                let fb = (vr_now - vel_i) * ((1.0 - gains.k3) / ts);
                // With `feedback_limit` its horizontal part is saturated in norm, the bound
                // grown with the path's speed by `feedback_limit.per_path_speed`.
                let fb = if self.config.feedback_limit {
                    let h = real::hypot(fb.x, fb.y);
                    let l = self.config.feedback_limit_m_s2
                        + self.config.feedback_limit_per_path_speed
                            * real::hypot(r0.vel.x, r0.vel.y);
                    if h > l && h.is_finite() {
                        Vector3::new(fb.x * (l / h), fb.y * (l / h), fb.z)
                    } else {
                        fb
                    }
                } else {
                    fb
                };
                let dist = rot * Vector3::new(learned_h[0], learned_h[1], 0.0) / ts;
                // The speed terms are a model of the force at a velocity: evaluate them where
                // each interval will fly (the reference's velocity plus today's error), in the
                // predicted body frame, instead of holding today's value.
                // With `aero_split` the drag belief too.
                let (dist1, dist2) = if (self.config.speed_terms || split) && warm {
                    let at = |v: Vector3<Real>| {
                        let b = rot_next.transpose() * v;
                        let h = SpeedTerms::of_velocity(&b, ts);
                        let mut s = self.ident.net.speed_part(&h, &ctl_weights);
                        if split {
                            s += self.aero_drag(&b);
                        }
                        dist + rot_next * Vector3::new(s.x, s.y, 0.0) / ts
                    };
                    let err = vel_i - r0.vel;
                    (at(r1.vel + err), at(r2.vel + err))
                } else {
                    (dist, dist)
                };
                // Acceleration over [k+1, k+2] and [k+2, k+3] (midpoints when ZOH-corrected).
                let (a1, a2) = if self.config.zoh_correction {
                    ((r1.acc + r2.acc) * 0.5, r2.acc * 1.5 - r1.acc * 0.5)
                } else {
                    (r1.acc, r2.acc)
                };
                let up = Vector3::new(0.0, 0.0, g);
                let psi1 = att_next.z;
                let psi2 = r2.yaw + gains.k1[2] * crate::math::wrap_pi(att_next.z - r1.yaw);
                let solve = if self.config.tilt_cone {
                    tilt_in_cone
                } else {
                    tilt_for_specific_force
                };
                // The specific force each interval asks for. With `correction_filter` the
                // correction the references add to the path's acceleration (the velocity-error
                // feedback less the disturbance) is low-passed; the path's own is not.
                // With `correction_filter_split` the feedback and the disturbance pass their
                // own filters.
                let (sf1, sf2) = if self.config.correction_filter {
                    let c = if self.config.correction_filter_split {
                        let f = Vector3::from(self.corr_lp.step([fb.x, fb.y, fb.z]));
                        let d = Vector3::from(self.corr_dist_lp.step([dist.x, dist.y, dist.z]));
                        f - d
                    } else {
                        let c = fb - dist;
                        Vector3::from(self.corr_lp.step([c.x, c.y, c.z]))
                    };
                    (a1 + up + (c + dist - dist1), a2 + up + (c + dist - dist2))
                } else {
                    (a1 + fb + up - dist1, a2 + fb + up - dist2)
                };
                (
                    solve(&sf1, psi1, g, tilt_max),
                    solve(&sf2, psi2, g, tilt_max),
                )
            }
        };
        // Saturation-aware references: roll and pitch move towards the tilts above no faster
        // than the saturated sliding mode can make the vehicle follow (see
        // `tilt_accel_limit`); inside that limit they are the tilts themselves.
        let att_r0 = self
            .att_ref
            .unwrap_or(Vector3::new(tilt1.0, tilt1.1, r1.yaw));
        let rate0 = match self.att_ref_prev {
            Some(prev) => (att_r0 - prev) / ts,
            // No history: the references start at rest.
            None => Vector3::zeros(),
        };
        let accel = self.tilt_accel_limit();
        // The targets' own rate, for the moving-target shaper (k+1 -> k+2, held for k+2).
        let moving = self.config.shape_moving_target;
        let target_rate = ((tilt2.0 - tilt1.0) / ts, (tilt2.1 - tilt1.1) / ts);
        let shape = |r: Real, w: Real, target: Real, target_rate: Real| {
            if moving {
                shape_moving_reference(r, w, target, target_rate, accel, ts)
            } else {
                shape_reference(r, w, target, accel, ts)
            }
        };
        let att_r1 = Vector3::new(
            shape(att_r0.x, rate0.x, tilt1.0, target_rate.0),
            shape(att_r0.y, rate0.y, tilt1.1, target_rate.1),
            r1.yaw,
        );
        let rate1 = (att_r1 - att_r0) / ts;
        let att_r2 = Vector3::new(
            shape(att_r1.x, rate1.x, tilt2.0, target_rate.0),
            shape(att_r1.y, rate1.y, tilt2.1, target_rate.1),
            r2.yaw,
        );

        // With `tilt_rate_reference` the references block A steers to one step on move by the
        // targets' own rate plus a share of the rest of their change: the feedback part of
        // that change is a differentiated estimate.
        let (att_f1, att_f2) = if self.config.tilt_rate_reference
            && self.config.angle_law == AngleLaw::LookAhead
        {
            let share = self.config.tilt_rate_feedback_share;
            let towards = |from: Vector3<Real>, to: Vector3<Real>| {
                // `share = 1` gives `b` exactly: the law without the option.
                let mv = |a: Real, b: Real, rate: Real| b * share + (a + rate * ts) * (1.0 - share);
                Vector3::new(
                    mv(from.x, to.x, target_rate.0),
                    mv(from.y, to.y, target_rate.1),
                    to.z,
                )
            };
            (towards(att_r0, att_r1), towards(att_r1, att_r2))
        } else {
            (att_r1, att_r2)
        };

        // 4. Block A at k and k+1 (eq. 10 and its one-step-ahead form).
        let z1 = attitude_error(&att, &att_r0);
        let f1 = attitude_error(&att, &att_f1);
        // A predicted state may sit at the singularity the measured one was checked against.
        let theta = if predicted {
            pitch_off_singularity(x.theta)
        } else {
            x.theta
        };
        let x2r = rotational_pseudo_control(&b1_inverse(ts, x.phi, theta)?, &f1, &z1, &gains.k1);
        let z2 = x.rates() - x2r;
        let z1_next = attitude_error(&att_next, &att_r1);
        let f1_next = attitude_error(&att_next, &att_f2);
        // The measured attitude was accepted above; only its one-step prediction can reach the
        // singularity (e.g. θ = 1.5, q = 3.5): keep that B1 invertible instead of refusing.
        let b1_inv_next = b1_inverse(ts, att_next.x, pitch_off_singularity(att_next.y))?;
        let x2r_next = rotational_pseudo_control(&b1_inv_next, &f1_next, &z1_next, &gains.k1);

        // 5. Block B sliding mode (eqs. 21-22): S1,k+1 = f̃2 + v1 with f̃2 = f2 − x2r,k+1.
        // With a reaching law (vehicle option) S1,k+1 = λ1 S1,k instead of 0.
        let reach = if self.config.reaching {
            Vector3::from(self.config.reaching_rot)
        } else {
            Vector3::zeros()
        };
        // With the measured angular disturbance (vehicle option) f2 is the rates plus what the
        // IMU says the believed moments did not cause, not the drift's model of it.
        let f2 = match self.rot_dist {
            Some(d) if warm => x.rates() + d * ts,
            _ => drift.rates,
        };
        let v1_eq = if reach != Vector3::zeros() {
            x2r_next - f2 + z2.component_mul(&reach)
        } else {
            x2r_next - f2
        };
        let v1 = saturate(&v1_eq, self.bounds.v1_0);
        let moments = v1.component_div(&t.b2);

        // 6. Block D, actuated row (eqs. 20, 23): body w_{k+1} that gives block C's inertial
        // climb rate at k+1 given the unactuated u_{k+1}, v_{k+1}.
        // row[2] = cos φ cos θ of the predicted attitude. The floor is never reached in flight:
        // the total tilt of the references is kept within 45° (cone; cos² 45° = 0.5 with the
        // per-axis clamps) and block A holds the attitude near them, so row[2] stays near
        // cos 45° = 0.71 or above; it only guards states far from any
        // reference (≥ 84° of tilt), where it keeps u4 finite and of the right sign.
        let row = rot_next.row(2);
        // With a reaching law (vehicle option) the climb-rate error contracts by λ2 per step
        // instead of vanishing in one.
        let climb = if self.config.reaching && self.config.reaching_climb > 0.0 {
            vr_next.z + (vel_i.z - vr_now.z) * self.config.reaching_climb
        } else {
            vr_next.z
        };
        let w_target = (climb - row[0] * f4.x - row[1] * f4.y) / row[2].max(0.1);
        let v2_eq = w_target - f4.z;
        let v2 = saturate_scalar(v2_eq, self.bounds.v2_0);
        let requested = Wrench {
            roll: moments.x,
            pitch: moments.y,
            yaw: moments.z,
            thrust: v2 / t.b4,
        };
        self.att_ref_prev = Some(att_r0);
        self.att_ref = Some(att_r1);
        // Written in place (`xhat` is the identifier's, set by the caller): no copy on the stack.
        let tel = &mut self.tel;
        tel.s1 = z2;
        tel.s2 = z4;
        tel.z1 = z1;
        tel.z3 = z3;
        tel.att_ref = att_r0;
        tel.sat_v1 = v1 != v1_eq;
        tel.sat_v2 = v2 != v2_eq;
        tel.x2r_next = x2r_next;
        Ok(requested)
    }
}
