//! The airframe through the C ABI: `NqParams.layout` (checked, converted both ways) and
//! `nq_controller_config_for`, the default configuration brought to an airframe and period as
//! the simulator brings it.

use core::ffi::CStr;
use core::ptr::null;
use neuroquad_core::params::Layout;
use neuroquad_ffi::config::NqControllerConfig;
use neuroquad_ffi::controller::*;
use neuroquad_ffi::kind::{NqControllerKind, KINDS};
use neuroquad_ffi::types::*;
use neuroquad_ffi::NqStatus;
use neuroquad_sim::controllers::{resolve, ControllerSpec};
use neuroquad_sim::source::{load, ScenarioSource};

fn default_params() -> NqParams {
    let mut p = NqParams::from(neuroquad_core::Params::default());
    assert_eq!(unsafe { nq_params_default(&mut p) }, NqStatus::Ok);
    p
}

fn config_for(kind: u32, p: &NqParams) -> NqControllerConfig {
    let mut c = NqControllerConfig::core_defaults();
    assert_eq!(
        unsafe { nq_controller_config_for(kind, p, &mut c) },
        NqStatus::Ok
    );
    c
}

fn config_default(kind: u32) -> NqControllerConfig {
    let mut c = NqControllerConfig::core_defaults();
    assert_eq!(
        unsafe { nq_controller_config_default(kind, &mut c) },
        NqStatus::Ok
    );
    c
}

#[test]
fn the_layout_is_plus_by_default_x_by_one_and_nothing_else() {
    let p = default_params();
    assert_eq!(p.layout, NQ_LAYOUT_PLUS);
    let x = NqParams {
        layout: NQ_LAYOUT_X,
        ..p
    };
    let mut field = null();
    assert_eq!(unsafe { nq_params_validate(&x, &mut field) }, NqStatus::Ok);
    assert_eq!(neuroquad_core::Params::from(x).layout, Layout::X);
    let bad = NqParams { layout: 2, ..p };
    assert_eq!(
        unsafe { nq_params_validate(&bad, &mut field) },
        NqStatus::InvalidParams
    );
    assert_eq!(unsafe { CStr::from_ptr(field) }, c"params.layout");
    let mut c = NqControllerConfig::core_defaults();
    assert_eq!(
        unsafe { nq_controller_config_for(0, &bad, &mut c) },
        NqStatus::InvalidParams
    );
}

#[test]
fn on_table_ii_at_20_ms_the_airframe_config_is_the_default() {
    let p = default_params();
    for def in KINDS.iter() {
        let k = def.kind as u32;
        assert!(config_for(k, &p) == config_default(k), "{:?}", def.kind);
    }
}

#[test]
fn on_the_crazyflie_the_abi_configures_what_the_simulator_builds() {
    // The built-in scenario at 500 Hz, as the simulator resolves neural-smc-vehicle for it.
    let sc = load(
        &ScenarioSource::Builtin("crazyflie".into()),
        &["airframe.ts_s=0.002".to_string()],
    )
    .unwrap();
    let model = sc.controller_model();
    let p = NqParams::from(model.params);
    assert_eq!(p.layout, NQ_LAYOUT_X);
    let kind = NqControllerKind::NeuralSmcVehicle as u32;
    let got = config_for(kind, &p).neural_smc.to_core().unwrap();
    let ControllerSpec::NeuralSmc { config: want, .. } =
        resolve("neural-smc-vehicle", &sc.controller, &model, 1).unwrap()
    else {
        panic!("not the neural family");
    };
    // Everything the airframe derives agrees (the actuator belief and the seeded weights are
    // the caller's to set).
    assert_eq!(got.gains, want.gains);
    assert_eq!(got.tau_max_nm, want.tau_max_nm);
    assert_eq!(got.tilt_max_rad, want.tilt_max_rad);
    assert_eq!(got.reaching_rot, want.reaching_rot);
    assert_eq!(got.rate_observer_gain, want.rate_observer_gain);
    assert_eq!(got.warmup_steps, want.warmup_steps);
    // And it is not the 20 ms default: k1 has the same time constant at a tenth of the period.
    let d = config_default(kind).neural_smc.to_core().unwrap();
    assert!((got.gains.k1[0].powi(10) - d.gains.k1[0]).abs() < 1e-12);
    assert!(got.tau_max_nm < 0.003);
}
