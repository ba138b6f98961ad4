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

    /// Moves the car by `delta` (x, y, θ) at once: a push.
    pub fn push(&mut self, delta: [f32; 3]) {
        for (s, d) in self.state.iter_mut().zip(delta) {
            *s += d;
        }
    }
}

/// A push at a control tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Push {
    /// The tick before whose sensor read the car is pushed.
    pub tick: u32,
    /// The displacement (x, y) and heading change.
    pub delta: [f32; 3],
}

/// The push of the pushed episode the firmware and the host both run (`docs/robustness.md`): the
/// committed policy's car, pushed 0.3 in −x at tick 30, reaches the end with chain recovery
/// (one re-entry, at tick 31, onto skill 3's path, where the push put it) and not with the
/// paper's forward-only chain, f32 and int8.
pub const DEMO_PUSH: Push = Push {
    tick: 30,
    delta: [-0.3, 0.0, 0.0],
};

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

/// One closed-loop run of a maze controller on the simulated car ([`dcil_runtime::closed_loop`]
/// at the maze's period): the firmware, `dcil eval --pushes` and the host tests run it.
pub fn closed_loop<const D: usize>(
    ctl: &mut crate::policy::Controller<'_, '_, D>,
    plant: &mut MazePlant,
    max_ticks: u32,
    before: impl FnMut(u32, &mut MazePlant),
    after: impl FnMut(Option<&dcil_runtime::TickReport<1>>, &MazePlant),
) -> (u32, dcil_runtime::Mode) {
    dcil_runtime::closed_loop(
        ctl,
        plant,
        crate::policy::PERIOD_US,
        max_ticks,
        before,
        after,
    )
}
