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
pub mod safety;
pub mod sil;
pub mod trace;

pub use controller::{
    ConfigError, Controller, ControllerConfig, DEFAULT_RECOVERY, MAX_STALE_BUDGET, Mode,
    RuntimeError, TickReport,
};
pub use hal::{Actuator, Clock, Sensor};
pub use safety::{FaultKind, SensorLimits};
pub use sil::closed_loop;
pub use trace::{ActionHash, Trace, TraceEntry};
