//! Fusing delayed measurements (module doc of [`crate::estimator`], "Latency"): a fix is
//! attached to the newest IMU instant at or before the instant it describes, fused there from
//! that instant's prior, and every later sample is re-propagated, re-fusing what was fused on
//! the way.
//!
//! A mocap frame carries a position and an attitude of the same instant.
//! [`Estimator::update_pose`] attaches both at once and replays once: at the instant the
//! replay always fuses position first, then attitude, so the result is the one
//! [`Estimator::update_position`] followed by [`Estimator::update_attitude`] gives (the second
//! call restores the same prior, fuses the same two fixes in the same order and replays the same
//! samples: equal to the last bit, tested), at half the re-propagations. Two separate 3-D
//! updates rather than one 6-D one: the attitude residual is taken about the nominal state the
//! position update left, exactly as the sequential path does, and each `S` stays a 3 x 3
//! Cholesky.

use crate::real::{span, Real, Time};

use super::propagate::{self, renormalise, ImuSample};
use super::update::{
    self, AttitudeMeasurement, PendingAttitude, PendingPosition, PoseMeasurement, PoseReport,
    PositionMeasurement, UpdateReport,
};
use super::{Estimator, EstimatorError, TIME_TOL};
use crate::math::clamp;
use nalgebra::{UnitQuaternion, Vector3};

/// The fixes of one call, before their instant is known.
#[derive(Clone, Copy)]
struct Fixes {
    /// Position and its per-axis variance.
    position: Option<(Vector3<Real>, Vector3<Real>)>,
    /// Attitude and its variance.
    attitude: Option<(UnitQuaternion<Real>, Real)>,
}

/// What fusing did: the NIS of each new fix and the intervals replayed.
struct Fused {
    position_nis: Real,
    attitude_nis: Real,
    replayed: usize,
}

impl<const N: usize> Estimator<N> {
    /// Fuse a position fix of the state `m.latency_s` before the latest IMU sample.
    pub fn update_position(
        &mut self,
        m: &PositionMeasurement,
    ) -> Result<UpdateReport, EstimatorError> {
        update::check_position(m)?;
        let f = self.fuse(
            m.latency_s,
            Fixes {
                position: Some((m.position, m.std.component_mul(&m.std))),
                attitude: None,
            },
        )?;
        Ok(UpdateReport {
            nis: f.position_nis,
            replayed: f.replayed,
        })
    }

    /// Fuse an attitude fix of the state `m.latency_s` before the latest IMU sample.
    pub fn update_attitude(
        &mut self,
        m: &AttitudeMeasurement,
    ) -> Result<UpdateReport, EstimatorError> {
        update::check_attitude(m)?;
        let f = self.fuse(
            m.latency_s,
            Fixes {
                position: None,
                attitude: Some((renormalise(m.attitude), m.std * m.std)),
            },
        )?;
        Ok(UpdateReport {
            nis: f.attitude_nis,
            replayed: f.replayed,
        })
    }

    /// Fuse a position and an attitude fix of the same instant, `m.latency_s` before the latest
    /// IMU sample, with one replay (the result of [`Estimator::update_position`] then
    /// [`Estimator::update_attitude`], for half the re-propagations). All or nothing: if either
    /// fix is refused (bad input, slot taken, gate), the filter is unchanged and the error
    /// names that fix; a caller who wants to keep the position when the attitude is gated
    /// fuses it alone.
    pub fn update_pose(&mut self, m: &PoseMeasurement) -> Result<PoseReport, EstimatorError> {
        update::check_pose(m)?;
        let f = self.fuse(
            m.latency_s,
            Fixes {
                position: Some((m.position, m.position_std.component_mul(&m.position_std))),
                attitude: Some((renormalise(m.attitude), m.attitude_std * m.attitude_std)),
            },
        )?;
        Ok(PoseReport {
            position_nis: f.position_nis,
            attitude_nis: f.attitude_nis,
            replayed: f.replayed,
        })
    }

    /// Attach the fixes to the instant at or before `t_now − latency`, fuse them there and
    /// replay the later samples. All-or-nothing for the new fixes.
    fn fuse(&mut self, latency: Real, new: Fixes) -> Result<Fused, EstimatorError> {
        let t_m = self.t - Time::from(latency);
        let too_old = EstimatorError::TooOld {
            latency_s: latency,
            covered_s: self.max_latency(),
        };
        let k = self
            .history
            .find_at_or_before(t_m, TIME_TOL)
            .ok_or(too_old)?;
        let newest = self.history.len() - 1;
        let tau = clamp(span(self.history.get(k).t, t_m), 0.0, Real::INFINITY);
        // The fixes attached at k, old and new (written to the history once they are accepted).
        let e = self.history.get(k);
        let (mut position, mut attitude) = (e.position, e.attitude);
        if let Some((z, var)) = new.position {
            if position.is_some() {
                return Err(EstimatorError::SlotTaken("position"));
            }
            position = Some(PendingPosition { z, var, tau });
        }
        if let Some((q, var)) = new.attitude {
            if attitude.is_some() {
                return Err(EstimatorError::SlotTaken("attitude"));
            }
            attitude = Some(PendingAttitude { q, var, tau });
        }
        // Fuse at instant k on a copy: a new fix's failure leaves everything as it was. Fixes
        // fused there before are re-fused, their failures ignored (as in the replay).
        let next = self.sample_after(k);
        let e = self.history.get(k);
        let (mut x, mut p) = (e.prior, *self.history.cov(self.history.slot(k)));
        let mut fused = Fused {
            position_nis: 0.0,
            attitude_nis: 0.0,
            replayed: newest - k,
        };
        // Position first, then attitude: the order the replay below uses.
        if let Some(pp) = position {
            let r = update::fuse_position(&mut x, &mut p, &pp, next.as_ref(), &self.cfg);
            if new.position.is_some() {
                fused.position_nis = r?;
            }
        }
        if let Some(pa) = attitude {
            let r = update::fuse_attitude(&mut x, &mut p, &pa, next.as_ref(), &self.cfg);
            if new.attitude.is_some() {
                fused.attitude_nis = r?;
            }
        }
        let e = self.history.get_mut(k);
        (e.position, e.attitude) = (position, attitude);
        // Replay: propagate through the stored samples, re-fusing what was fused on the way.
        // Measurements that were accepted once and fail now (a gate) are skipped. Each prior is
        // propagated where it is stored; the next step starts from the working copy `p` where
        // updates are attached (the posterior), else from the stored prior itself (`from`), so
        // a 15 x 15 is copied only where an update needs one.
        // The newest entry's slot holds the present covariance unless the free slot does
        // (`p_free`); the replay rewrites that slot, so the present covariance is kept in the
        // free one first: a failed replay then leaves it as it was.
        if !self.p_free && newest > k {
            let keep = self.history.free();
            let (now, kept) = self.history.cov_pair(self.history.slot(newest), keep);
            *kept = *now;
        }
        let mut from: Option<usize> = None;
        let mut finite = true;
        for j in (k + 1)..=newest {
            let cur = self.history.get(j).sample.unwrap_or(ImuSample {
                gyro: Vector3::zeros(),
                accel: Vector3::zeros(),
                dt: 0.0,
            });
            let prev = self.history.get(j - 1).sample.unwrap_or(cur);
            let (xn, f) = propagate::step_blocks(&x, &prev, &cur, self.cfg.gravity);
            x = xn;
            let next = self.sample_after(j);
            let slot = self.history.slot(j);
            finite &= match from {
                None => propagate::propagate_covariance_into(
                    &p,
                    &f,
                    &self.cfg,
                    self.history.cov_mut(slot),
                ),
                Some(s) => {
                    let (src, out) = self.history.cov_pair(s, slot);
                    propagate::propagate_covariance_into(src, &f, &self.cfg, out)
                }
            };
            let e = self.history.get_mut(j);
            e.prior = x;
            let (pos, att) = (e.position, e.attitude);
            if pos.is_none() && att.is_none() {
                from = Some(slot);
                continue;
            }
            p = *self.history.cov(slot);
            from = None;
            if let Some(pp) = pos {
                let _ = update::fuse_position(&mut x, &mut p, &pp, next.as_ref(), &self.cfg);
            }
            if let Some(pa) = att {
                let _ = update::fuse_attitude(&mut x, &mut p, &pa, next.as_ref(), &self.cfg);
            }
        }
        // The updates leave `P` finite or as it was: every number is finite when every
        // propagation's result was.
        if !x.is_finite() || !finite {
            if newest > k {
                self.p_free = true;
            }
            return Err(EstimatorError::Numerical("replay"));
        }
        self.x = x;
        // The posterior differs from the newest prior where updates are attached to the newest
        // instant (then `p` holds it, and it is kept in the history's free slot).
        self.p_free = from.is_none();
        if self.p_free {
            let free = self.history.free();
            *self.history.cov_mut(free) = p;
        }
        self.refresh_yaw();
        Ok(fused)
    }

    /// The sample that follows instant `k`, or the newest one for the newest instant.
    fn sample_after(&self, k: usize) -> Option<ImuSample> {
        if k + 1 < self.history.len() {
            self.history.get(k + 1).sample
        } else {
            self.history.get(k).sample
        }
    }
}
