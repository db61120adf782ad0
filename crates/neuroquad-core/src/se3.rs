//! STUB (replaced by feat/se3).
#![allow(missing_docs)]
use crate::controller::{check_inputs, Command, ControlError, Controller};
use crate::mixer::allocate;
use crate::params::Params;
use crate::reference::RefWindow;
use crate::state::{State, Thrusts, Wrench};

pub struct Se3Controller {
    params: Params,
}
impl Se3Controller {
    pub fn from_params(params: Params) -> Self {
        Se3Controller { params }
    }
}
impl Controller for Se3Controller {
    fn name(&self) -> &'static str {
        "se3"
    }
    fn step(&mut self, x: &State, r: &RefWindow, _a: &Thrusts) -> Result<Command, ControlError> {
        check_inputs(x, r)?;
        let w = Wrench {
            thrust: self.params.mass * self.params.gravity + 2.0 * (r.now().pos.z - x.z)
                - 2.0 * x.w,
            ..Wrench::default()
        };
        let a = allocate(&self.params, &w);
        Ok(Command {
            thrusts: a.thrusts,
            requested: w,
            saturated: a.saturated,
        })
    }
}
