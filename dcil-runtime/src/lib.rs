#![no_std]
#![forbid(unsafe_code)]
#![cfg_attr(
    not(test),
    deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)
)]
#![cfg_attr(not(test), deny(clippy::indexing_slicing))]
//! # dcil-runtime
//!
//! Runs a policy's chained skills on a fixed-rate controller loop, with no heap, no panic and
//! no surprise, identically on the host simulator and on a microcontroller.
//!
//! One [`Controller::tick`] = read the sensor → check it ([`safety`]) → project it to the goal
//! space → step dcil-core's skill chain → run the policy → clamp → write the actuator. Time
//! comes in as an argument; the [`hal`] traits plug the controller into real firmware, or into
//! an environment crate's simulated plant for simulation in the loop. The runtime knows no
//! environment.

pub mod controller;
pub mod hal;
pub mod latency;
pub mod safety;
pub mod sil;
pub mod trace;

pub use controller::{
    ConfigError, Controller, ControllerConfig, DEFAULT_RECOVERY, MAX_STALE_BUDGET, Mode,
    RuntimeError, TickReport,
};
pub use hal::{Actuator, Clock, Sensor};
pub use latency::{PredictedSensor, Predictor, RecordingActuator};
pub use safety::{FaultKind, SensorLimits};
pub use sil::{Degraded, closed_loop, closed_loop_degraded, closed_loop_predicted};
pub use trace::{ActionHash, Trace, TraceEntry};

#[doc(hidden)]
pub use dcil_core as __core;

/// An environment's device policy types, named once from its shape constants `STATE`, `GOAL`,
/// `ACTION`, `HIDDEN` and `SKILLS` (in scope where it is invoked): `INPUT`, `MACS`, `Params`,
/// `Loaded<'w>`, `Controller<'t, 'w, D>`, `load_into` and `load_in_place`. `$what` names the
/// environment in their docs ("maze", "Fetch", "quadrotor").
#[macro_export]
macro_rules! device_policy {
    ($what:literal) => {
        /// Policy input `[state, goal]`.
        pub const INPUT: usize = STATE + GOAL;
        /// Multiply-accumulates of one forward pass.
        pub const MACS: usize = INPUT * HIDDEN[0] + HIDDEN[0] * HIDDEN[1] + HIDDEN[1] * ACTION;

        #[doc = concat!("The ", $what, " actor's weights in RAM.")]
        pub type Params =
            $crate::__core::MlpParams<INPUT, { HIDDEN[0] }, { HIDDEN[1] }, ACTION>;
        #[doc = concat!("A loaded ", $what, " policy.")]
        pub type Loaded<'w> = $crate::__core::format::LoadedPolicy<
            'w,
            STATE,
            GOAL,
            INPUT,
            { HIDDEN[0] },
            { HIDDEN[1] },
            ACTION,
            SKILLS,
        >;
        #[doc = concat!("The controller over a ", $what, " policy, with a trace of the last `D` ticks.")]
        pub type Controller<'t, 'w, const D: usize> = $crate::Controller<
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

        #[doc = concat!("Loads a ", $what, " blob with its weights decoded into `params`.")]
        pub fn load_into<'w>(
            blob: &'w [u8],
            params: &'w mut Params,
        ) -> Result<Loaded<'w>, $crate::__core::format::LoadError> {
            $crate::__core::format::load_into(blob, params)
        }

        #[doc = concat!("Loads a ", $what, " blob whose weights the caller holds as `f32` (in place, from flash).")]
        pub fn load_in_place<'w>(
            blob: &'w [u8],
            weights: &'w [f32],
        ) -> Result<Loaded<'w>, $crate::__core::format::LoadError> {
            $crate::__core::format::load_in_place(blob, weights)
        }
    };
}
