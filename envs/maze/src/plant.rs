//! The simulated car as a sensor and an actuator, for simulation in the loop on the host and
//! on the microcontroller (the same [`dynamics`] as training).

use core::convert::Infallible;

use dcil_runtime::{Actuator, Sensor};

use crate::dynamics;

/// A simulated car: the sensor reads its state, the actuator steps it one control step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MazePlant {
    /// The car's state (x, y, θ).
    pub state: [f32; 3],
}

impl MazePlant {
    /// A car at `state`.
    pub const fn new(state: [f32; 3]) -> Self {
        Self { state }
    }
}

impl Sensor<3> for MazePlant {
    type Error = Infallible;
    fn read(&mut self, out: &mut [f32; 3]) -> Result<bool, Infallible> {
        *out = self.state;
        Ok(true)
    }
}

impl Actuator<1> for MazePlant {
    type Error = Infallible;
    fn write(&mut self, action: &[f32; 1]) -> Result<(), Infallible> {
        dynamics::step(&mut self.state, action[0]);
        Ok(())
    }
}
