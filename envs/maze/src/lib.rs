#![cfg_attr(not(feature = "train"), no_std)]
#![forbid(unsafe_code)]
#![cfg_attr(
    not(test),
    deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)
)]
//! # dcil-maze
//!
//! The Dubins maze of the DCIL paper as one dcil environment. Everything the maze is, and
//! nothing of the policy (that is `dcil-core`):
//!
//! - [`dynamics`]: the car, the walls, the zones, exactly as the authors' code defines them
//!   (`no_std`, libm), so trainer, host tests and firmware simulate the same car.
//! - [`policy`]: the maze's device policy shape, named once ([`policy::Loaded`],
//!   [`policy::Controller`], …), its goal space, action bounds and sensor limits.
//! - [`plant`]: the simulated car as a sensor and an actuator, for simulation in the loop on
//!   the host and on a microcontroller.
//! - [`committed`]: the committed maze policy blob, 4-aligned for in-place loading.
//! - With the `train` feature (std): `env::DubinsMaze`, the trainer's environment, and
//!   `rrt`, the seeded demonstrations.

pub mod committed;
pub mod dynamics;
pub mod plant;
pub mod policy;

#[cfg(feature = "train")]
pub mod env;
#[cfg(feature = "train")]
pub mod rrt;

pub use plant::{DEMO_PUSH, MazePlant, Push};
