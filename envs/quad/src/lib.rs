#![cfg_attr(not(feature = "train"), no_std)]
#![forbid(unsafe_code)]
#![cfg_attr(
    not(test),
    deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)
)]
//! # dcil-quad
//!
//! A planar quadrotor flying a slalom through three gates, as one dcil environment (the third,
//! added by `docs/new-environment.md`). Everything the quadrotor is, and nothing of the policy
//! (that is `dcil-core`):
//!
//! - [`dynamics`]: the body, its two rotors, the gates and the collision rule (`no_std`,
//!   libm), so trainer, host tests and firmware fly the same quadrotor.
//! - [`policy`]: the device policy shape, named once, its goal space (x, z), action bounds and
//!   sensor limits.
//! - [`plant`]: the simulated quadrotor as a sensor and an actuator, for simulation in the loop
//!   on the host and on a microcontroller.
//! - [`committed`]: the committed quadrotor policy blob, 4-aligned for in-place loading.
//! - With the `train` feature (std): `env::Quad`, the trainer's environment, and `expert`, the
//!   scripted pilot's seeded demonstrations.
//!
//! Its compatibility problem (the paper's §3): a skill's goal is a position, but the next skill
//! was trained from the demonstration's state there. A quadrotor that arrives tilted or fast
//! is in a state the next skill never started from, and may crash into the gate after it.

pub mod committed;
pub mod dynamics;
pub mod plant;
pub mod policy;

#[cfg(feature = "train")]
pub mod env;
#[cfg(feature = "train")]
pub mod expert;

pub use plant::QuadPlant;

/// The environment's name in settings and on the command line (`--env quad`).
#[cfg(feature = "train")]
pub const NAME: dcil_train::config::EnvName = dcil_train::config::EnvName::named("quad");
