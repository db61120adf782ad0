//! A flight-controller-shaped entry point: one control step through a C ABI, no std, no heap.
#![no_std]

use neuroquad_core::controller::Controller;
use neuroquad_core::neural::NeuralSmc;
use neuroquad_core::params::QBALL_X4;
use neuroquad_core::reference::{RefPoint, RefWindow};
use neuroquad_core::se3::Se3Controller;
use neuroquad_core::state::{State, Thrusts};

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    loop {}
}

/// One step of `c` from a 12-element state into four thrusts: 0 on success, 1 on refusal.
///
/// # Safety
/// `state` must point to 12 readable f64, `thrusts` to 4 writable f64.
unsafe fn step_with(c: &mut dyn Controller, state: *const f64, thrusts: *mut f64) -> i32 {
    let mut a = [0.0; 12];
    for (i, v) in a.iter_mut().enumerate() {
        *v = *state.add(i);
    }
    let r = RefWindow::constant(RefPoint::default());
    match c.step(&State::from_array(a), &r, &Thrusts::uniform(3.5)) {
        Ok(cmd) => {
            for i in 0..4 {
                *thrusts.add(i) = cmd.thrusts.0[i];
            }
            0
        }
        Err(_) => 1,
    }
}

/// One step of the paper's neural sliding-mode controller (RHONN + EKF + block control + SMC).
///
/// # Safety
/// `state` must point to 12 readable f64, `thrusts` to 4 writable f64.
#[no_mangle]
pub unsafe extern "C" fn nq_neural_step(state: *const f64, thrusts: *mut f64) -> i32 {
    step_with(&mut NeuralSmc::from_params(QBALL_X4), state, thrusts)
}

/// One step of the SE(3) baseline controller.
///
/// # Safety
/// `state` must point to 12 readable f64, `thrusts` to 4 writable f64.
#[no_mangle]
pub unsafe extern "C" fn nq_step(state: *const f64, thrusts: *mut f64) -> i32 {
    step_with(&mut Se3Controller::from_params(QBALL_X4), state, thrusts)
}
