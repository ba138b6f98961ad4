#![forbid(unsafe_code)]
#![cfg_attr(not(feature = "mujoco"), no_std)]
//! # dcil-fetch
//!
//! The Fetch shelf task of the DCIL paper (its Figure 7) as a dcil environment: the Fetch arm
//! must grasp a box on a table and put it into a shelf compartment, from one demonstration.
//!
//! - [`layout`]: the state vector, the action vector and the goal projection (gripper xyz and
//!   an "object grasped" flag), named once.
//! - With the `mujoco` feature, [`sim`]: the scene (`scene.xml`, dcil's own MJCF with the
//!   robot model and meshes of the gymnasium-robotics wheel) on MuJoCo 3.17.0 through
//!   mujoco-rs: 7 arm torques and 2 finger positions per action, 20 substeps of 2 ms, and a
//!   reset to any saved simulator state, bit for bit.
//!
//! Without features the crate is `no_std` (the layout, the device policy's shape and the
//! committed Fetch policy, for firmware); `bash ci.sh fetch` installs MuJoCo and the assets
//! from PyPI and runs the tests (`docs/fetch.md`).

pub mod committed;
#[cfg(feature = "train")]
pub mod env;
pub mod layout;
pub mod pil;
pub mod policy;

#[cfg(feature = "mujoco")]
pub mod expert;
#[cfg(feature = "mujoco")]
pub mod sim;

/// The environment's name in settings and on the command line (`--env fetch`).
#[cfg(feature = "train")]
pub const NAME: dcil_train::config::EnvName = dcil_train::config::EnvName::named("fetch");

/// The scene, with `{ASSETS}` where the gymnasium-robotics assets directory goes.
pub const SCENE_TEMPLATE: &str = include_str!("../scene.xml");

/// The scene with its assets at `assets` (the directory `ci.sh` fills).
#[cfg(feature = "mujoco")]
pub fn scene_xml(assets: &std::path::Path) -> String {
    SCENE_TEMPLATE.replace("{ASSETS}", &assets.display().to_string())
}
