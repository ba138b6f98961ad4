//! The Fetch task's deployed policy, named once (as `dcil_maze::policy` for the maze).

use dcil_core::ActionBounds;
use dcil_core::format;

pub use crate::layout::{ACTION, GOAL, STATE};

/// The actor's hidden widths on the device (and so in training). The authors used three
/// layers of 512; dcil-core's actor has two, and docs/fetch.md gives the measured trade-off.
pub const HIDDEN: [usize; 2] = [128, 128];
/// Skill capacity of the device's table.
pub const SKILLS: usize = format::MAX_SKILLS;

dcil_runtime::device_policy!("Fetch");

/// The device policy of a run trained in the fingers' goal space (`env.goal = "fingers"`,
/// [`crate::layout::fingers_goal_space`]): the same state, widths and actions, a 7-value goal.
pub mod fingers {
    pub use super::{ACTION, HIDDEN, SKILLS, STATE};
    /// Both fingers' xyz and the grasped flag.
    pub const GOAL: usize = crate::layout::FINGERS_GOAL;

    dcil_runtime::device_policy!("Fetch (fingers' goal)");
}

/// Every action in [−1, 1] (the simulator maps each onto its actuator's range).
pub const fn action_bounds() -> ActionBounds<ACTION> {
    ActionBounds::UNIT
}

/// One state as the runtime's sensor: it reads the same fresh sample every tick (a simulator's
/// observation on the host, a frame received over the link on the MCU).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observed(pub [f32; STATE]);

impl dcil_runtime::Sensor<STATE> for Observed {
    type Error = core::convert::Infallible;
    fn read(&mut self, out: &mut [f32; STATE]) -> Result<bool, Self::Error> {
        *out = self.0;
        Ok(true)
    }
}

/// An actuator that keeps the last action written (to send it, or to compare it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Held(pub [f32; ACTION]);

impl dcil_runtime::Actuator<ACTION> for Held {
    type Error = core::convert::Infallible;
    fn write(&mut self, a: &[f32; ACTION]) -> Result<(), Self::Error> {
        self.0 = *a;
        Ok(())
    }
}

/// The range a real robot's state can take: body positions within 3 m of the world's origin,
/// unit quaternions, joint speeds below 100 (rad or m)/s, flags 0 or 1.
pub fn sensor_limits() -> dcil_runtime::SensorLimits<STATE> {
    use crate::layout::{BODIES, CONTACTS, NV, POSE};
    let mut low = [0.0f32; STATE];
    let mut high = [1.0f32; STATE];
    for b in 0..BODIES.len() {
        low[b * POSE..b * POSE + 3].fill(-3.0);
        high[b * POSE..b * POSE + 3].fill(3.0);
        low[b * POSE + 3..b * POSE + 7].fill(-1.0);
    }
    let v0 = BODIES.len() * POSE;
    low[v0..v0 + NV].fill(-100.0);
    high[v0..v0 + NV].fill(100.0);
    debug_assert_eq!(v0 + NV, CONTACTS);
    dcil_runtime::SensorLimits { low, high }
}
