//! The simulated quadrotor as a sensor and an actuator, for simulation in the loop on the host
//! and on the microcontroller (the same [`dynamics`] as training).

use core::convert::Infallible;

use dcil_runtime::{Actuator, Sensor};

use crate::dynamics;
use crate::policy::{self, ACTION, STATE};

/// A simulated quadrotor: the sensor reads its state, the actuator flies it one control step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuadPlant {
    /// The state (x, z, θ, ẋ, ż, θ̇).
    pub state: [f32; STATE],
}

impl QuadPlant {
    /// A quadrotor at `state`.
    pub const fn new(state: [f32; STATE]) -> Self {
        Self { state }
    }
}

impl Sensor<STATE> for QuadPlant {
    type Error = Infallible;
    fn read(&mut self, out: &mut [f32; STATE]) -> Result<bool, Infallible> {
        *out = self.state;
        Ok(true)
    }
}

impl Actuator<ACTION> for QuadPlant {
    type Error = Infallible;
    fn write(&mut self, action: &[f32; ACTION]) -> Result<(), Infallible> {
        dynamics::step(&mut self.state, *action);
        Ok(())
    }
}

/// One closed-loop flight of a quadrotor controller ([`dcil_runtime::closed_loop`] at the
/// quadrotor's period): the firmware, `dcil eval` and the host tests run it.
pub fn closed_loop<const D: usize>(
    ctl: &mut policy::Controller<'_, '_, D>,
    plant: &mut QuadPlant,
    max_ticks: u32,
    before: impl FnMut(u32, &mut QuadPlant),
    after: impl FnMut(Option<&dcil_runtime::TickReport<ACTION>>, &QuadPlant),
) -> (u32, dcil_runtime::Mode) {
    dcil_runtime::closed_loop(ctl, plant, policy::PERIOD_US, max_ticks, before, after)
}
