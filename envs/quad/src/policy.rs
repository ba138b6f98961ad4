//! The quadrotor's deployed policy, named once: every user of the shape (firmware, tools,
//! tests, the trainer's actor widths) refers to these.

use dcil_core::format::{self, LoadError, LoadedPolicy};
use dcil_core::{ActionBounds, GoalSpace, MlpParams};
use dcil_runtime::SensorLimits;

use crate::dynamics;

/// State (x, z, θ, ẋ, ż, θ̇).
pub const STATE: usize = 6;
/// Goal (x, z).
pub const GOAL: usize = 2;
/// The state's coordinates by name (CSV headers).
pub const STATE_NAMES: [&str; STATE] = ["x", "z", "theta", "vx", "vz", "omega"];
/// Policy input `[state, goal]`.
pub const INPUT: usize = STATE + GOAL;
/// The actor's hidden widths on the device (and so in training).
pub const HIDDEN: [usize; 2] = [64, 64];
/// Two rotor commands.
pub const ACTION: usize = 2;
/// The controller's tick period in microseconds (0.1 s, [`dynamics::SUBSTEPS`] ·
/// [`dynamics::DT`]).
pub const PERIOD_US: u64 = 100_000;
/// Skill capacity of the device's table.
pub const SKILLS: usize = format::MAX_SKILLS;

/// Multiply-accumulates of one forward pass.
pub const MACS: usize = INPUT * HIDDEN[0] + HIDDEN[0] * HIDDEN[1] + HIDDEN[1] * ACTION;

/// The actor's weights in RAM.
pub type Params = MlpParams<INPUT, { HIDDEN[0] }, { HIDDEN[1] }, ACTION>;
/// A loaded quadrotor policy.
pub type Loaded<'w> =
    LoadedPolicy<'w, STATE, GOAL, INPUT, { HIDDEN[0] }, { HIDDEN[1] }, ACTION, SKILLS>;
/// The controller over a quadrotor policy, with a trace of the last `D` ticks.
pub type Controller<'t, 'w, const D: usize> = dcil_runtime::Controller<
    't,
    'w,
    STATE,
    GOAL,
    INPUT,
    { HIDDEN[0] },
    { HIDDEN[1] },
    ACTION,
    SKILLS,
    D,
>;

/// Loads a quadrotor blob with its weights decoded into `params`.
pub fn load_into<'w>(blob: &'w [u8], params: &'w mut Params) -> Result<Loaded<'w>, LoadError> {
    format::load_into(blob, params)
}

/// Loads a quadrotor blob whose weights the caller holds as `f32` (in place, from flash).
pub fn load_in_place<'w>(blob: &'w [u8], weights: &'w [f32]) -> Result<Loaded<'w>, LoadError> {
    format::load_in_place(blob, weights)
}

/// p_G: the body's (x, z).
pub fn goal_space() -> GoalSpace<STATE, GOAL> {
    GoalSpace::prefix()
}

/// Each rotor command in [−1, 1] (0 is half the most thrust: level hover).
pub const fn action_bounds() -> ActionBounds<ACTION> {
    ActionBounds::UNIT
}

/// The range a real quadrotor's state can take: inside the world, tilt and rates within the
/// dynamics' limits with a margin for sensor noise.
pub const fn sensor_limits() -> SensorLimits<STATE> {
    let v = 1.5 * dynamics::V_MAX;
    let w = 1.5 * dynamics::OMEGA_MAX;
    SensorLimits {
        low: [0.0, 0.0, -1.5 * dynamics::THETA_MAX, -v, -v, -w],
        high: [
            dynamics::WIDTH,
            dynamics::HEIGHT,
            1.5 * dynamics::THETA_MAX,
            v,
            v,
            w,
        ],
    }
}
